#pragma once
// The language blocks' system prompts, embedded at build time from prompts/*.md.

#include <string_view>
#include <vector>

namespace narrate::prompts {

/// The prompt called `name` (e.g. "task_planner_two_arms"); throws std::out_of_range.
std::string_view get(std::string_view name);
/// Every embedded prompt's name.
std::vector<std::string_view> names();

}  // namespace narrate::prompts
