// Task Planner answers: single-arm and two-arm plans, wrapped in prose, and the rejections.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "narrate/core/error.hpp"
#include "narrate/language/plan.hpp"

namespace narrate::language {
namespace {

using ::testing::HasSubstr;

std::string error_of(const std::string& text, std::vector<std::string> arms = {""}) {
  try {
    parse_plan(text, arms);
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

TEST(Plan, SingleArmPlanInsideAFence) {
  const Plan p = parse_plan(
      "Here is the plan:\n```json\n[\"open_gripper()\", \"move the gripper above the red cube\", "
      "\"move the gripper down to the red cube\", \"close_gripper()\"]\n```",
      {""});
  ASSERT_EQ(p.tasks.size(), 4u);
  EXPECT_TRUE(p.tasks[0].gripper);
  EXPECT_EQ(p.tasks[0].actions.at(""), GripperAction::Open);
  EXPECT_FALSE(p.tasks[1].gripper);
  EXPECT_EQ(p.tasks[1].text, "move the gripper above the red cube");
  EXPECT_EQ(p.tasks[3].actions.at(""), GripperAction::Close);
  EXPECT_EQ(describe(p.tasks[3]), "[gripper] close");
}

TEST(Plan, TwoArmStepsAsThePaperWritesThem) {
  const Plan p = parse_plan(
      R"J(["left robot: move the gripper to the left handle of the pan. right robot: move the gripper to the right handle of the pan",
          "left robot: close_gripper(). right robot: close_gripper()",
          "right robot: open_gripper(). left robot: do nothing",
          "left robot: do nothing. right robot: do nothing"])J",
      {"left", "right"});
  ASSERT_EQ(p.tasks.size(), 3u);  // the last one does nothing at all
  EXPECT_FALSE(p.tasks[0].gripper);
  EXPECT_EQ(p.tasks[1].actions.size(), 2u);
  EXPECT_EQ(p.tasks[2].actions.size(), 1u);
  EXPECT_EQ(p.tasks[2].actions.at("right"), GripperAction::Open);
}

TEST(Plan, Rejections) {
  EXPECT_THAT(error_of("I cannot help with that."), HasSubstr("no JSON list of sub-tasks"));
  EXPECT_THAT(error_of("[\"move\", 3]"), HasSubstr("sub-task 2: expected a string"));
  EXPECT_THAT(error_of("[\"\"]"), HasSubstr("sub-task 1: is empty"));
  EXPECT_THAT(error_of("[\"move above the cube and close_gripper()\"]"),
              HasSubstr("mixes a gripper action with other text"));
  EXPECT_THAT(error_of("[\"close_gripper()\"]", {"left", "right"}),
              HasSubstr("does not say which robot"));
  EXPECT_THAT(
      error_of("[\"left robot: close_gripper(). right robot: move up\"]", {"left", "right"}),
      HasSubstr("make them two sub-tasks"));
  EXPECT_THAT(error_of("[\"do nothing\"]"), HasSubstr("no sub-task to do"));
  EXPECT_THAT(error_of("[" + std::string(70000, ' ') + "]"), HasSubstr("64 KiB"));
}

}  // namespace
}  // namespace narrate::language
