// The perception block built from data (runner::ScenePerception from a PerceptionSetup): the
// robot self-filter's arms come from the cell description and match the simulator's, and a
// setup that does not fit its options is refused by name.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "narrate/core/error.hpp"
#include "narrate/runner/episode_parts.hpp"
#include "narrate/runner/perception_block.hpp"
#include "narrate/runner/scene_perception.hpp"
#include "narrate/sim/posed_visuals.hpp"
#include "narrate/sim/robot_visuals.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::runner {
namespace {

using ::testing::HasSubstr;

// The first pose of `a` and `b` that differ, or "" when every shape sits alike (bit for bit).
std::string first_difference(const std::vector<sim::VisualShape>& a,
                             const std::vector<sim::VisualShape>& b) {
  if (a.size() != b.size())
    return std::to_string(a.size()) + " shapes against " + std::to_string(b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].pose.position != b[i].pose.position ||
        a[i].pose.orientation.coeffs() != b[i].pose.orientation.coeffs())
      return "shape " + std::to_string(i);
  return "";
}

TEST(PerceptionBlock, TheArmsDrawnFromTheCellDescriptionAreTheSimulatorsToTheBit) {
  // The self-filter parses each arm's URDF as the robot published it and poses it at the base
  // the description gives: the shapes must be the simulator's own at the same posture.
  const sim::SceneSpec scene = sim::make_scene(sim::Task::CookSteak, 3);
  const episode::CellDescription cell = cell_description(scene);
  ASSERT_EQ(cell.arms.size(), 2u);  // the premise: two arms, bases apart
  std::vector<sim::RobotPosture> postures;
  std::vector<sim::VisualShape> drawn;
  for (std::size_t i = 0; i < cell.arms.size(); ++i) {
    const episode::ArmDescription& a = cell.arms[i];
    std::vector<double> q = a.home;
    q[1] += 0.3 * static_cast<double>(i + 1);
    postures.push_back({scene.robots[i].name, q, 0.05});
    const sim::RobotDescription d = sim::parse_urdf(a.urdf, ".", a.urdf_source());
    sim::Pose base;
    base.position = a.base_position;
    base.orientation = a.base_orientation;
    const auto movable = sim::movable_positions(d, a.finger_joints, q, 0.05, a.urdf_source());
    for (auto& v : sim::robot_visuals(d, base, movable)) drawn.push_back(v);
  }
  const auto truth = sim::posed_robot_visuals(scene, postures);
  ASSERT_GT(truth.size(), 20u);
  EXPECT_EQ(first_difference(drawn, truth), "");
}

TEST(PerceptionBlock, AWrongNumberOfArmJointsIsRefusedNamingTheArm) {
  const episode::CellDescription cell = cell_description(sim::make_scene(sim::Task::Stack, 1));
  const episode::ArmDescription& a = cell.arms[0];
  const sim::RobotDescription d = sim::parse_urdf(a.urdf, ".", a.urdf_source());
  EXPECT_THAT(
      [&] {
        sim::movable_positions(d, a.finger_joints, {0.0, 0.0}, 0.08, "arm x");
      },
      ::testing::ThrowsMessage<InputError>(HasSubstr("arm x: 2 joint positions")));
}

// A Stack cell's scene and its perception setup (two cameras calibrated on the board), made
// once for the tests below.
const sim::SceneSpec& stack_scene() {
  static const sim::SceneSpec scene = sim::make_scene(sim::Task::Stack, 2);
  return scene;
}
const PerceptionSetup& stack_setup() {
  static const PerceptionSetup setup = perception_setup_of(stack_scene(), PerceptionOptions{}, 2);
  return setup;
}
std::vector<episode::ArmSetup> stack_arms() { return episode_arms(stack_scene()); }

TEST(PerceptionSetup, TheSimulatedSetupHasEveryCameraTheObjectsAndTheRobot) {
  ASSERT_EQ(stack_setup().calibrations.size(), 2u);
  EXPECT_EQ(stack_setup().calibrations[0].camera, "front");
  EXPECT_EQ(stack_setup().calibrations[1].camera, "side");
  EXPECT_FALSE(stack_setup().cell.objects.empty());
  EXPECT_EQ(stack_setup().robot.arms.size(), 1u);
  EXPECT_NO_THROW(ScenePerception(stack_setup(), stack_arms(), PerceptionOptions{}, 0.001));
}

TEST(PerceptionSetup, ACalibrationOfAnotherCameraIsRefusedByName) {
  PerceptionSetup s = stack_setup();
  std::swap(s.calibrations[0], s.calibrations[1]);
  EXPECT_THAT([&] { ScenePerception(s, stack_arms(), PerceptionOptions{}, 0.001); },
              ::testing::ThrowsMessage<InputError>(
                  HasSubstr("the calibration of camera 'side' given for camera 'front'")));
}

TEST(PerceptionSetup, AMissingCalibrationIsRefused) {
  PerceptionSetup s = stack_setup();
  s.calibrations.pop_back();
  EXPECT_THAT([&] { ScenePerception(s, stack_arms(), PerceptionOptions{}, 0.001); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("1 calibrations for 2 cameras")));
}

TEST(PerceptionSetup, AnArmWhoseUrdfDoesNotParseIsRefusedByTheSelfFilter) {
  PerceptionSetup s = stack_setup();
  s.robot.arms[0].urdf = "<robot name='x'><link name='a'/>";
  EXPECT_THAT([&] { ScenePerception(s, stack_arms(), PerceptionOptions{}, 0.001); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("robot self-filter")));
}

TEST(PerceptionSetup, TheJudgeSaysHowFarEachCalibratedCameraIsFromTheTruth) {
  PerceptionFigures f =
      ScenePerception(stack_setup(), stack_arms(), PerceptionOptions{}, 0.001).figures();
  ASSERT_EQ(f.cameras.size(), 2u);
  EXPECT_TRUE(f.calibration.empty());  // the block has no truth: the lines are the judge's
  CalibratedCamera exact = f.cameras[0];
  const Eigen::Isometry3d truth = stack_scene().camera("front").world_from_camera;
  const Eigen::Quaterniond q(truth.linear());
  for (int i = 0; i < 3; ++i) exact.position[i] = truth.translation()[i];
  exact.orientation[0] = q.x(), exact.orientation[1] = q.y(), exact.orientation[2] = q.z();
  exact.orientation[3] = q.w();
  CalibratedCamera elsewhere = exact;
  elsewhere.camera = "ceiling";  // not a camera of the simulated cell: no line
  const auto lines = calibration_lines(stack_scene(), {f.cameras[0], exact, elsewhere});
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_THAT(lines[0], HasSubstr("front: "));
  EXPECT_THAT(lines[0], HasSubstr("off the true pose"));
  EXPECT_EQ(lines[1], "front: 0.00 mm, 0.000 deg off the true pose");
}

TEST(PerceptionSetup, TheTextsTheParticipantsLatchCarryTheSetupToTheBit) {
  // The perception participant reads the cell and each calibration as the simulator and the
  // cameras latch them: read back, they must be what the one-process run is built from, so both
  // runs perceive alike.
  const PerceptionSetup& s = stack_setup();
  const std::string cell_text = perception::perception_cell_json(s.cell);
  EXPECT_EQ(perception::perception_cell_json(perception::parse_perception_cell(cell_text, "t")),
            cell_text);
  ASSERT_EQ(s.calibrations.size(), 2u);
  for (const auto& c : s.calibrations) {
    // What the simulated camera latches, as the perception participant parses it.
    const perception::CameraCalibration back = perception::parse_calibration(
        sim_camera_calibration_yaml(stack_scene(), c.camera, 2), "/camera/x/calibration");
    EXPECT_EQ(back.world_from_camera.matrix(), c.world_from_camera.matrix()) << c.camera;
    EXPECT_EQ(back.info.k, c.info.k) << c.camera;
    EXPECT_EQ(back.info.p, c.info.p) << c.camera;
  }
}

TEST(PerceptionSetup, ACalibrationWrittenOutAndReadBackIsNotAlwaysTheSameDouble) {
  // The premise of latching a calibration's text as is (never re-writing what was parsed): the
  // quaternion's round trip through a rotation matrix moves the last bits of one of the cameras.
  bool moved = false;
  for (const auto& c : stack_setup().calibrations) {
    const auto again = perception::parse_calibration(perception::calibration_yaml(c), "t");
    moved |= again.world_from_camera.matrix() != c.world_from_camera.matrix();
  }
  EXPECT_TRUE(moved);
}

}  // namespace
}  // namespace narrate::runner
