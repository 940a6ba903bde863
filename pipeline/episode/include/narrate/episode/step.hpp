#pragma once
// A plan's steps as the episode executes them.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/dialect/od_answer.hpp"
#include "narrate/language/plan.hpp"

namespace narrate::episode {

/// One sub-task: a motion (its OD answer comes from the plan file or the Optimization
/// Designer) or gripper actions.
struct Step {
  language::SubTask task;
  std::optional<dialect::OdAnswer> od;
};

/// A scripted plan (the paper's "expert as TP and OD" mode): {"tasks": [{"text": "...",
/// "od": {OD answer}}, {"text": "close_gripper()"}, ...]}; every motion carries its answer.
/// Throws InputError naming the task and the problem.
std::vector<Step> parse_plan_file(std::string_view json_text, const std::vector<std::string>& arms,
                                  std::string_view source = "plan");

}  // namespace narrate::episode
