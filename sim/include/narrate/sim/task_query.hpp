#pragma once
// What a task's query asks the judges to check: the stack's base, the pyramid's base cubes and
// the objects to keep where they were.

#include <string>
#include <string_view>
#include <vector>

#include "narrate/sim/scenes.hpp"

namespace narrate::sim {

/// What the query asks for, as the judges need it.
struct TaskQuery {
  std::string stack_base = "blue_cube";
  std::vector<std::string> pyramid_base = {"red_cube", "blue_cube"};
  std::vector<std::string> keep;  ///< objects to leave where they were
};

/// Reads the query for a task: the base cube ("on top of the blue one"), the pyramid's base
/// ("red and blue cube at the base"), and "keep X at its original position". Throws InputError
/// when a cube task's query does not decide its base.
TaskQuery parse_query(Task task, std::string_view query);

}  // namespace narrate::sim
