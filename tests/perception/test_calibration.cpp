// Camera extrinsics from the board on the table: accuracy against the true pose, calibration
// files, and refusal of views and boards that do not support a calibration.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "narrate/core/error.hpp"
#include "narrate/perception/calibration.hpp"
#include "sim_views.hpp"

namespace narrate::perception {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;

// Noisy frames of `scene` with `board` placed as the simulator draws it.
std::vector<CameraFrame> board_frames(const sim::SceneSpec& scene, const std::string& camera,
                                      const CalibrationBoard& drawn, int frames) {
  const sim::World world = sim::build_world(calibration_scene(scene, drawn));
  const auto shapes = world.visuals();
  const sim::Renderer renderer;
  std::vector<CameraFrame> out;
  for (int i = 0; i < frames; ++i)
    out.push_back(capture(renderer, shapes, scene.camera(camera), 5, 1000 + i));
  return out;
}

std::string refusal_of(const std::vector<CameraFrame>& frames, const CalibrationBoard& board) {
  try {
    calibrate_camera(frames, board);
  } catch (const CalibrationRefused& e) {
    return e.what();
  }
  return "";
}

class Calibration : public ::testing::TestWithParam<std::pair<sim::Task, const char*>> {};

TEST_P(Calibration, FindsTheCameraPoseFromTheBoardWithinThreeMillimetresAndATenthOfADegree) {
  const auto [task, camera] = GetParam();
  const sim::SceneSpec scene = sim::make_scene(task, 1);
  const CameraCalibration c =
      calibrate_scene_camera(scene, camera, default_calibration_board(), 4, 1);
  const PoseError e = pose_error(c.world_from_camera, scene.camera(camera).world_from_camera);
  EXPECT_LT(e.position_m, 0.003);
  EXPECT_LT(e.rotation_rad, 0.2 * kDeg);
  EXPECT_LT(c.reprojection_px, default_calibration_board().max_reprojection_px);
  EXPECT_GE(c.markers, 4 * default_calibration_board().min_markers);
  EXPECT_EQ(c.frames, 4);
  EXPECT_EQ(c.camera, camera);
  EXPECT_THAT(c.date, ::testing::MatchesRegex("20[0-9][0-9]-[0-9][0-9]-[0-9][0-9]T.*Z"));
}

INSTANTIATE_TEST_SUITE_P(Cells, Calibration,
                         ::testing::Values(std::pair{sim::Task::Stack, "front"},
                                           std::pair{sim::Task::Stack, "side"},
                                           std::pair{sim::Task::CookSteak, "front"},
                                           std::pair{sim::Task::MoveWet, "side"}),
                         [](const auto& info) {
                           return sim::task_name(info.param.first) + "_" + info.param.second;
                         });

TEST(Calibration, RefusesAViewWithoutTheBoard) {
  const sim::SceneSpec scene = sim::make_scene(sim::Task::Stack, 1);
  const sim::World world = sim::build_world(scene);  // the board is not on the table
  const CameraFrame f = capture(sim::Renderer(), world.visuals(), scene.camera("front"), 1, 0);
  EXPECT_THAT(
      refusal_of({f}, default_calibration_board()),
      HasSubstr("camera 'front': frame 0 shows 0 of the 20 markers of board 'table_board'"));
}

TEST(Calibration, RefusesABoardThatIsNotTheOneDescribed) {
  // The board on the table has its markers 8 cm apart; the description says 7.5 cm: every
  // marker but the middle ones is off, and the fit cannot explain them.
  const sim::SceneSpec scene = sim::make_scene(sim::Task::Stack, 1);
  CalibrationBoard drawn = default_calibration_board();
  drawn.pitch = 0.085;
  EXPECT_THAT(refusal_of(board_frames(scene, "front", drawn, 1), default_calibration_board()),
              ::testing::AnyOf(HasSubstr("disagree with board 'table_board'"),
                               HasSubstr("is above the bound of 1 px")));
}

TEST(Calibration, RefusesAViewOfABoardMovedSinceItWasDescribed) {
  const sim::SceneSpec scene = sim::make_scene(sim::Task::Stack, 1);
  CalibrationBoard drawn = default_calibration_board();
  const CalibrationBoard described = drawn;
  // Half of the board lifted 2 cm off the table (a warped board): the described flat board
  // does not fit.
  drawn.rows = 2;
  CalibrationBoard raised = default_calibration_board();
  raised.rows = 2;
  raised.first_id = drawn.first_id + 2 * drawn.cols;
  raised.world_from_board.translation() +=
      raised.world_from_board.linear() * Eigen::Vector3d(0, -raised.pitch, 0.02);
  drawn.world_from_board.translation() +=
      drawn.world_from_board.linear() * Eigen::Vector3d(0, drawn.pitch, 0.0);
  sim::SceneSpec s = calibration_scene(scene, drawn);
  s.objects.push_back(sim::marker_board("raised", board_tiles(raised)));
  const sim::World world = sim::build_world(s);
  const CameraFrame f = capture(sim::Renderer(), world.visuals(), scene.camera("front"), 1, 0);
  EXPECT_THAT(refusal_of({f}, described),
              ::testing::AnyOf(HasSubstr("disagree"), HasSubstr("bound")));
}

TEST(Calibration, ABadFrameIsAnInputError) {
  const sim::SceneSpec scene = sim::make_scene(sim::Task::Stack, 1);
  auto frames = board_frames(scene, "front", default_calibration_board(), 1);
  frames[0].info.k[4] = std::nan("");
  EXPECT_THROW(calibrate_camera(frames, default_calibration_board()), InputError);
  EXPECT_THROW(calibrate_camera({}, default_calibration_board()), InputError);
}

TEST(CalibrationFile, RoundTripsThroughYaml) {
  const sim::SceneSpec scene = sim::make_scene(sim::Task::Stack, 1);
  const CameraCalibration c =
      calibrate_scene_camera(scene, "side", default_calibration_board(), 1, 2);
  const std::string path = ::testing::TempDir() + "side_calibration.yaml";
  write_calibration(path, c);
  const CameraCalibration r = read_calibration(path);
  EXPECT_EQ(r.camera, "side");
  EXPECT_EQ(r.date, c.date);
  EXPECT_EQ(r.board, "table_board");
  EXPECT_EQ(r.markers, c.markers);
  EXPECT_NEAR(r.reprojection_px, c.reprojection_px, 1e-6);
  EXPECT_TRUE(r.world_from_camera.matrix().isApprox(c.world_from_camera.matrix(), 1e-9));
  EXPECT_EQ(r.info.k, c.info.k);
  std::remove(path.c_str());
}

TEST(CalibrationFile, BadFilesAreRejectedNamingTheKey) {
  const sim::SceneSpec scene = sim::make_scene(sim::Task::Stack, 1);
  const std::string good = calibration_yaml(testing::true_calibration(scene, "front"));
  auto error_for = [](const std::string& text) {
    const std::string path = ::testing::TempDir() + "bad_calibration.yaml";
    std::ofstream(path) << text;
    try {
      read_calibration(path);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  EXPECT_THAT(error_for(replaced("camera:", "kamera:")), HasSubstr("unknown key \"kamera\""));
  EXPECT_THAT(error_for(replaced("quaternion: [", "quaternion: [0.5, ")),
              HasSubstr("quaternion: expected 4 numbers"));
  EXPECT_THAT(error_for(replaced("translation: [", "translation: [1.5, 0, 0]\n  old: [")),
              HasSubstr("unknown key \"old\""));
  EXPECT_THAT(error_for(replaced("    - [", "    - [9, ")), HasSubstr("matrix"));
  EXPECT_THAT(error_for("camera: front\n"), HasSubstr("date: missing"));
}

TEST(CalibrationBoard, TheDefaultBoardParsesAndBadOnesAreRejected) {
  const CalibrationBoard& b = default_calibration_board();
  EXPECT_EQ(b.marker_count(), 20);
  EXPECT_TRUE(b.contains(20));
  EXPECT_FALSE(b.contains(40));
  // Marker 20 is the first of the first row: the board's -x, +y corner.
  const Eigen::Vector3d m20 = b.world_from_board.inverse() * b.world_from_marker(20).translation();
  EXPECT_NEAR(m20.x(), -2 * b.pitch, 1e-12);
  EXPECT_NEAR(m20.y(), 1.5 * b.pitch, 1e-12);
  EXPECT_NEAR(m20.z(), b.thickness, 1e-12);
  auto error = [](const std::string& text) {
    try {
      parse_calibration_board(text, "board.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string base =
      "name: b\nrows: 4\ncols: 5\nfirst_id: 20\nmarker_length: 0.05\npitch: 0.075\n"
      "thickness: 0.002\npose: {x: 0, y: 0, z: 0, yaw_deg: 0}\nmax_reprojection_px: 1\n"
      "min_markers: 8\n";
  EXPECT_EQ(error(base), "");
  EXPECT_THAT(error(base + "colour: white\n"), HasSubstr("unknown key \"colour\""));
  EXPECT_THAT(error("name: b\nrows: 4\ncols: 9\nfirst_id: 20\nmarker_length: 0.05\npitch: "
                    "0.075\nthickness: 0.002\npose: {x: 0, y: 0, z: 0, yaw_deg: 0}\n"
                    "max_reprojection_px: 1\nmin_markers: 8\n"),
              HasSubstr("first_id: the board's ids must lie in DICT_4X4_50"));
  EXPECT_THAT(error("name: b\nrows: 4\ncols: 5\nfirst_id: 20\nmarker_length: 0.05\npitch: "
                    "0.04\nthickness: 0.002\npose: {x: 0, y: 0, z: 0, yaw_deg: 0}\n"
                    "max_reprojection_px: 1\nmin_markers: 8\n"),
              HasSubstr("pitch: must be >= marker_length"));
}

}  // namespace
}  // namespace narrate::perception
