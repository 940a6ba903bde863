#pragma once
// Task Planner answers: a list of sub-tasks in natural language, some of them gripper actions
// (`open_gripper()`, `close_gripper()`; for two arms "left robot: close_gripper(). right robot:
// do nothing"). Parsed tolerantly (prose, fences), validated strictly.

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/core/gripper_action.hpp"

namespace narrate::language {

/// One step of a plan: a motion for the Optimization Designer, or gripper actions per arm.
struct SubTask {
  std::string text;
  bool gripper = false;                          ///< a gripper step (no motion)
  std::map<std::string, GripperAction> actions;  ///< arm ("" single) -> action
};

/// A Task Planner answer.
struct Plan {
  std::vector<SubTask> tasks;
};

/// Parses a TP answer for the given arms ({""} or {"left", "right"}); throws InputError with
/// a message meant to go back to the planner ("sub-task 3: ...").
Plan parse_plan(std::string_view text, const std::vector<std::string>& arms);

/// The sub-task as one line for logs ("[gripper] left: close" or the text).
std::string describe(const SubTask& task);

}  // namespace narrate::language
