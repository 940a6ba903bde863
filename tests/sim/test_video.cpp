// Episode videos through ffmpeg: a short clip of a moving arm, and the errors.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdio>
#include <filesystem>

#include "narrate/core/error.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/scenes.hpp"
#include "narrate/sim/video.hpp"

namespace narrate::sim {
namespace {

std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[256];
  while (fgets(buf, sizeof buf, p)) out += buf;
  pclose(p);
  return out;
}

TEST(Video, AnEpisodeClipIsAPlayableMp4) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("narrate_sim_video_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "episode.mp4").string();
  const SceneSpec scene = make_scene(Task::Stack, 1);
  World w = build_world(scene);
  const Camera cam = scene.camera("viewer").resized(161, 121);  // odd sizes get padded
  const Renderer r;
  {
    VideoWriter video(path, 161, 121, 30.0);
    for (int f = 0; f < 15; ++f) {
      w.step(33);  // the arm sags without torques: the clip shows motion
      video.write(r.render_color(w.visuals(), cam, 1));
    }
    EXPECT_EQ(video.frames(), 15);
    video.close();
  }
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_GT(std::filesystem::file_size(path), 1000u);
  const std::string probe =
      run("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
          "stream=codec_name,width,height,nb_read_frames -of csv=p=0 '" +
          path + "'");
  EXPECT_THAT(probe, ::testing::HasSubstr("h264,162,122,15"));
  std::filesystem::remove_all(dir);
}

TEST(Video, BadFramesAndFailuresAreReported) {
  VideoWriter video((std::filesystem::temp_directory_path() / "narrate_bad_size.mp4").string(), 64,
                    48);
  RgbImage small{32, 24, std::vector<std::uint8_t>(32 * 24 * 3, 0)};
  EXPECT_THROW(video.write(small), InputError);
  video.close();
  std::filesystem::remove(std::filesystem::temp_directory_path() / "narrate_bad_size.mp4");
  EXPECT_THROW(VideoWriter("x.mp4", 64, 48, 30.0, "/nonexistent/ffmpeg"), InputError);
  EXPECT_THROW(VideoWriter("x.mp4", 0, 48), InputError);
  // ffmpeg cannot create the file: writing or closing says so.
  VideoWriter bad("/nonexistent/dir/x.mp4", 64, 48);
  RgbImage frame{64, 48, std::vector<std::uint8_t>(64 * 48 * 3, 128)};
  EXPECT_THROW(
      {
        for (int i = 0; i < 200; ++i) bad.write(frame);
        bad.close();
      },
      InputError);
}

}  // namespace
}  // namespace narrate::sim
