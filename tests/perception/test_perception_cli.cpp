// narrate perception markers | estimate | snapshot | calibrate | cell, run as a user would.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "cli/run_cli.hpp"
#include "narrate/perception/calibration.hpp"
#include "narrate/perception/camera_frame.hpp"
#include "narrate/perception/cell_json.hpp"
#include "sim_views.hpp"

namespace narrate::perception {
namespace {

using narrate::testing::run_narrate;
using nlohmann::json;
using ::testing::HasSubstr;

// A noisy front-camera picture of a cube scene and its camera info, written for the CLI.
struct Picture {
  std::string image, info;
};

Picture write_picture(const std::string& stem, double fx_scale = 1.0) {
  const auto v = testing::view_of(sim::make_scene(sim::Task::Stack, 1));
  Picture p{::testing::TempDir() + stem + ".png", ::testing::TempDir() + stem + ".json"};
  sim::RgbImage img;
  img.width = v.frames[0].color.width;
  img.height = v.frames[0].color.height;
  img.pixels = v.frames[0].color.data;
  sim::write_png(p.image, img);
  CameraInfo info = v.frames[0].info;
  info.k[0] *= fx_scale;
  std::ofstream(p.info) << camera_info_json(info);
  return p;
}

TEST(PerceptionCli, MarkersListsEveryCubeMarkerWithItsPoseInTheOpticalFrame) {
  const Picture p = write_picture("cli_markers");
  const auto r =
      run_narrate("perception markers --image " + p.image + " --camera-info " + p.info + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = json::parse(r.out);
  ASSERT_TRUE(out.is_array());
  std::set<int> ids;
  for (const auto& m : out) {
    ids.insert(m["id"].get<int>());
    ASSERT_EQ(m["corners"].size(), 4u);
    ASSERT_TRUE(m["position"].is_array());
    EXPECT_GT(m["position"][2].get<double>(), 0.4);  // in front of the camera, metres
    EXPECT_LT(m["position"][2].get<double>(), 1.0);
    EXPECT_EQ(m["orientation"].size(), 4u);
  }
  EXPECT_EQ(ids, (std::set<int>{1, 2, 3, 4}));
}

TEST(PerceptionCli, MarkersRejectsBadCameraInfoNamingTheField) {
  const Picture p = write_picture("cli_markers_bad");
  std::ofstream(p.info)
      << R"({"width": 640, "height": 480, "k": [null, 0, 320, 0, 600, 240, 0, 0, 1]})";
  auto r = run_narrate("perception markers --image " + p.image + " --camera-info " + p.info);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("k[0] (fx): must be finite and > 0"));
  std::ofstream(p.info)
      << R"({"width": 320, "height": 240, "k": [300, 0, 160, 0, 300, 120, 0, 0, 1]})";
  r = run_narrate("perception markers --image " + p.image + " --camera-info " + p.info);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("color.width x height: 640x480 but camera_info is 320x240"));
}

TEST(PerceptionCli, EstimatePrintsEveryObjectWithItsTruthAndError) {
  const auto r = run_narrate("perception estimate --task clean --seed 2 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_GT(out["latency_ms"].get<double>(), 0.0);
  ASSERT_EQ(out["objects"].size(), 2u);
  for (const auto& o : out["objects"]) {
    EXPECT_THAT(o["name"].get<std::string>(), ::testing::AnyOf("pan", "sponge"));
    ASSERT_TRUE(o["position"].is_array()) << o.dump();
    EXPECT_EQ(o["truth"]["position"].size(), 3u);
    EXPECT_TRUE(o["truth"]["yaw"].is_number());
    EXPECT_LT(o["error_mm"].get<double>(), 5.0) << o.dump();
    EXPECT_LT(o["yaw_error_deg"].get<double>(), 3.0) << o.dump();
    EXPECT_EQ(o["cameras"], json({"front", "side"}));
  }
  // It calibrated the cameras from the board first, and said so.
  EXPECT_THAT(r.err, HasSubstr("calibrated front from the board"));
}

TEST(PerceptionCli, CalibrateWritesAFileTheEstimateReadsAndRefusesABadBoard) {
  const std::string front = ::testing::TempDir() + "cli_front.yaml";
  const std::string side = ::testing::TempDir() + "cli_side.yaml";
  auto r = run_narrate("perception calibrate --camera front --frames 2 --out " + front);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("against the true pose: position"));
  EXPECT_EQ(read_calibration(front).camera, "front");
  ASSERT_EQ(run_narrate("perception calibrate --camera side --frames 2 --out " + side).code, 0);
  r = run_narrate("perception snapshot --task stack --calibration " + front + " --calibration " +
                  side + " --out " + ::testing::TempDir() + "cli_snapshot.png");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("markers"));
  EXPECT_GT(std::filesystem::file_size(::testing::TempDir() + "cli_snapshot.png"), 10000u);

  // A board put where the camera cannot see it: refused, nothing written.
  const std::string board = ::testing::TempDir() + "cli_board.yaml";
  std::ofstream(board) << "name: away\nrows: 4\ncols: 5\nfirst_id: 20\nmarker_length: 0.0495\n"
                          "pitch: 0.075\nthickness: 0.002\npose: {x: -0.13, y: 1.6, z: 0.0, "
                          "yaw_deg: 90.0}\nmax_reprojection_px: 1.0\nmin_markers: 8\n";
  const std::string refused = ::testing::TempDir() + "cli_refused.yaml";
  std::filesystem::remove(refused);
  r = run_narrate("perception calibrate --camera front --frames 1 --board " + board + " --out " +
                  refused);
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.err, HasSubstr("calibration refused, nothing written: camera 'front': frame 0 "
                               "shows 0 of the 20 markers of board 'away'"));
  EXPECT_FALSE(std::filesystem::exists(refused));
  r = run_narrate("perception calibrate --camera nope");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("unknown camera 'nope'"));
}

TEST(PerceptionCli, CellWritesWhatPerceptionLooksForAndTheParticipantRefusesABrokenOne) {
  const std::string path = ::testing::TempDir() + "cli_cell.json";
  auto r = run_narrate("perception cell --task clean --seed 2 --out " + path);
  ASSERT_EQ(r.code, 0) << r.err;
  const PerceptionCell cell = read_perception_cell(path);
  std::set<std::string> names;
  for (const auto& o : cell.objects) names.insert(o.state.name);
  EXPECT_TRUE(names.count("pan")) << r.err;
  EXPECT_TRUE(names.count("sponge"));
  EXPECT_FALSE(cell.cell.markers.entries().empty());
  // The same file with one object's shape misspelt: the participant refuses it before it joins,
  // naming the file and the element.
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find("\"shape\": \"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("\"shape\": \"").size(), "\"shape\": \"x");
  const std::string broken = ::testing::TempDir() + "cli_cell_broken.json";
  std::ofstream(broken) << text;
  r = run_narrate("node perception --task clean --cell " + broken + " --join-timeout 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr(broken + ": cell.objects[0].shape"));
  r = run_narrate("perception cell --task nope");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("nope"));
}

}  // namespace
}  // namespace narrate::perception
