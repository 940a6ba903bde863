// The camera participant's recorded and V4L2 sources (narrate node camera): a recorded sequence
// is published as read, and a missing device or file is refused, named.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <future>

#include <narrate_msgs/SensorPubSubTypes.h>

#include "cli/run_cli.hpp"
#include "narrate/dds/bus.hpp"
#include "narrate/perception/camera_frame.hpp"
#include "narrate/sim/render.hpp"

namespace narrate {
namespace {

using testing::CliRun;
using ::testing::HasSubstr;
using Image = sensor_msgs::msg::Image;
using ImageReader = dds::Reader<Image, sensor_msgs::msg::ImagePubSubType>;
using InfoReader =
    dds::Reader<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>;

std::string temp_dir(const std::string& what) {
  const std::string d =
      ::testing::TempDir() + "narrate_camera_" + what + "_" + std::to_string(getpid());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// A recorded sequence of `frames` 8x6 frames, written with the project's image writers.
std::string write_sequence(const std::string& what, int frames) {
  const std::string d = temp_dir(what);
  perception::CameraInfo info =
      perception::CameraInfo::from(PinholeIntrinsics{8, 6, 7.0, 7.0, 3.5, 2.5});
  std::ofstream(d + "/camera_info.json") << perception::camera_info_json(info);
  for (int i = 0; i < frames; ++i) {
    sim::RgbImage c{8, 6, {}};
    sim::DepthImage z{8, 6, {}};
    for (int p = 0; p < 48; ++p) {
      for (int ch = 0; ch < 3; ++ch) c.pixels.push_back(static_cast<std::uint8_t>(p * 5 + ch + i));
      z.metres.push_back(0.5f + 0.01f * static_cast<float>(p + i));
    }
    char name[16];
    std::snprintf(name, sizeof name, "%06d", i);
    sim::write_png(d + "/" + name + "_color.png", c);
    sim::write_depth_png(d + "/" + name + "_depth.png", z);
  }
  return d;
}

TEST(CameraParticipant, ARecordedSequenceIsPublishedAsRead) {
  const std::string dir = write_sequence("dir", 3);
  dds::BusOptions b;
  b.partition = "test-camera-dir-" + std::to_string(getpid());
  b.name = "test_viewer";
  dds::Bus bus(b);
  ImageReader color(bus, "/camera/rec/color/image_raw", dds::TopicKind::Frames);
  ImageReader depth(bus, "/camera/rec/aligned_depth_to_color/image_raw", dds::TopicKind::Frames);
  InfoReader info(bus, "/camera/rec/color/camera_info", dds::TopicKind::Frames);
  // It waits for a reader of every topic, then plays (50 frames a second) and exits.
  auto run = std::async(std::launch::async, [&] {
    return testing::run_narrate("node camera --task stack --name rec --rate 50 --source dir:" +
                                dir + " --partition " + b.partition);
  });
  const auto any = [](const auto&) { return true; };
  for (int i = 0; i < 3; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "/%06d", i);
    const auto c = color.wait_for(any, {}, "the camera", 60.0);
    const auto d = depth.wait_for(any, {}, "the camera", 60.0);
    const auto ci = info.wait_for(any, {}, "the camera", 60.0);
    ASSERT_TRUE(c && d && ci);
    const perception::ColorImage want_c = perception::read_color_image(dir + name + "_color.png");
    const perception::DepthImageMm want_d = perception::read_depth_image(dir + name + "_depth.png");
    EXPECT_EQ(c->encoding(), "rgb8");
    EXPECT_EQ(c->width(), 8u);
    EXPECT_EQ(c->data(), want_c.data);
    EXPECT_EQ(c->header().frame_id(), "rec_color_optical_frame");
    EXPECT_EQ(d->encoding(), "16UC1");
    ASSERT_EQ(d->data().size(), 2 * want_d.data.size());
    for (std::size_t p = 0; p < want_d.data.size(); ++p)
      EXPECT_EQ(d->data()[2 * p] | (d->data()[2 * p + 1] << 8), want_d.data[p]) << p;
    EXPECT_EQ(ci->k()[0], 7.0);
    // Stamps: the frame's index over the rate.
    EXPECT_EQ(c->header().stamp().nanosec(), static_cast<std::uint32_t>(20000000 * i));
  }
  const CliRun r = run.get();
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(CameraParticipant, AMissingDeviceOrFileIsRefusedNamingIt) {
  const std::string dir = temp_dir("bad");
  std::ofstream(dir + "/ci.json") << perception::camera_info_json(
      perception::CameraInfo::from(PinholeIntrinsics{}));
  const CliRun dev = testing::run_narrate(
      "node camera --task stack --name front --source v4l2:/dev/narrate_no_such_video "
      "--camera-info " +
      dir + "/ci.json");
  EXPECT_EQ(dev.code, 2);
  EXPECT_THAT(dev.err, HasSubstr("v4l2:/dev/narrate_no_such_video: no such device"));
  const CliRun no_info =
      testing::run_narrate("node camera --task stack --name front --source v4l2:/dev/video0");
  EXPECT_EQ(no_info.code, 2);
  EXPECT_THAT(no_info.err, HasSubstr("needs --camera-info"));
  const CliRun no_json =
      testing::run_narrate("node camera --task stack --name f --source dir:" + dir);
  EXPECT_EQ(no_json.code, 2);
  EXPECT_THAT(no_json.err, HasSubstr(dir + "/camera_info.json"));
  const std::string seq = write_sequence("nodepth", 2);
  std::filesystem::remove(seq + "/000001_depth.png");
  const CliRun no_depth =
      testing::run_narrate("node camera --task stack --name f --source dir:" + seq);
  EXPECT_EQ(no_depth.code, 2);
  EXPECT_THAT(no_depth.err, HasSubstr(seq + "/000001_depth.png: missing"));
  const CliRun bad_source = testing::run_narrate("node camera --task stack --name f --source usb");
  EXPECT_EQ(bad_source.code, 2);
  EXPECT_THAT(bad_source.err, HasSubstr("--source \"usb\""));
  const CliRun bad_rate = testing::run_narrate("node camera --task stack --name f --rate 7");
  EXPECT_EQ(bad_rate.code, 2);
  EXPECT_THAT(bad_rate.err, HasSubstr("not a multiple of the MPC period"));
}

}  // namespace
}  // namespace narrate
