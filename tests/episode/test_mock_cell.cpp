// The mock robot's cell (runner::MockCell): the task's arms from their description, moving by
// their own dynamics; what it refuses, how its gripper moves, when its episode ends and what its
// verdict says.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "narrate/core/error.hpp"
#include "narrate/runner/episode_parts.hpp"
#include "narrate/runner/mock_cell.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::runner {
namespace {

using ::testing::HasSubstr;

episode::CellDescription steak_cell() {
  return cell_description(sim::make_scene(sim::Task::CookSteak, 2));
}

// Commands that hold each arm of `cell` against gravity (the arms at rest at their home).
std::vector<episode::ArmOutput> gravity_commands(const MockCell& mock,
                                                 const std::vector<episode::ArmSetup>& arms) {
  std::vector<episode::ArmOutput> out;
  const auto in = mock.inputs();
  for (std::size_t i = 0; i < arms.size(); ++i) out.push_back({arms[i].model.gravity(in[i].q), {}});
  return out;
}

TEST(MockCell, ItsArmsStartAtHomeAndStayThereUnderGravityCompensation) {
  const episode::CellDescription cell = steak_cell();
  MockCell mock(cell, 10.0, 1.0);
  const auto arms = episode::arm_setups(cell);
  const auto start = mock.inputs();
  ASSERT_EQ(start.size(), 2u);
  EXPECT_EQ(start[0].q, Eigen::Map<const Eigen::VectorXd>(cell.arms[0].home.data(), 7));
  EXPECT_EQ(start[1].gripper_width, 0.08);
  EXPECT_TRUE(mock.objects().empty());
  for (int k = 0; k < 500; ++k) {
    mock.apply(gravity_commands(mock, arms));
    mock.step();
  }
  EXPECT_NEAR(mock.time(), 0.5, 1e-9);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_LT((mock.inputs()[i].q - start[i].q).norm(), 1e-9);
}

TEST(MockCell, TheGripperClosesAtItsFingerSpeedAndHoldingKeepsThePosture) {
  const episode::CellDescription cell = cell_description(sim::make_scene(sim::Task::Stack, 1));
  MockCell mock(cell, 10.0, 1.0);
  const auto arms = episode::arm_setups(cell);
  auto out = gravity_commands(mock, arms);
  out[0].gripper = tracker::GripperCommand{0.0, 20.0};
  mock.apply(out);
  for (int k = 0; k < 400; ++k) mock.step();  // held since no torques came after the first
  EXPECT_NEAR(mock.inputs()[0].gripper_width, 0.08 - 0.4 * 2 * 0.05, 1e-9) << "2 fingers";
  for (int k = 0; k < 600; ++k) mock.step();
  EXPECT_EQ(mock.inputs()[0].gripper_width, 0.0);
  const auto before = mock.inputs()[0].q;
  mock.hold_arms();
  for (int k = 0; k < 1000; ++k) mock.step();
  EXPECT_LT((mock.inputs()[0].q - before).norm(), 0.01);
}

TEST(MockCell, CommandsThatDoNotFitTheArmsAreRefusedAndNothingIsApplied) {
  const episode::CellDescription cell = steak_cell();
  MockCell mock(cell, 10.0, 1.0);
  const auto arms = episode::arm_setups(cell);
  auto out = gravity_commands(mock, arms);
  out.pop_back();
  try {
    mock.apply(out);
    FAIL() << "one arm's commands for two arms";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("commands for 1 arms, the cell has 2"));
  }
  out = gravity_commands(mock, arms);
  out[1].torque(3) = std::nan("");
  try {
    mock.apply(out);
    FAIL() << "a NaN torque was applied";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("arm 'right'"));
  }
  mock.step();
  EXPECT_TRUE(mock.inputs()[1].q.allFinite());
}

TEST(MockCell, ItsEpisodeSucceedsWhenThePlanFinishesInTime) {
  const episode::CellDescription cell = cell_description(sim::make_scene(sim::Task::Stack, 1));
  MockCell late(cell, 0.01, 0.0);
  for (int k = 0; k < 10; ++k) late.step();
  EXPECT_TRUE(late.over());
  const RunResult r = late.result(false, false);
  EXPECT_FALSE(r.success);
  EXPECT_THAT(r.reasons, ::testing::Contains("time limit reached"));
  MockCell done(cell, 10.0, 0.005);
  done.step();
  done.mark_finished();
  for (int k = 0; k < 5; ++k) done.step();
  EXPECT_TRUE(done.over());
  EXPECT_TRUE(done.result(false, true).success);
  EXPECT_NEAR(done.result(false, true).time_s, 0.001, 1e-12);
}

}  // namespace
}  // namespace narrate::runner
