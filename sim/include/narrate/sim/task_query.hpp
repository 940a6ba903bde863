#pragma once
// What a task's query asks the judges to check: the stack's base, the pyramid's base and top,
// and the objects to keep where they were. Read by the shared instruction reader
// (narrate/core/instruction.hpp), so the judges read a query as the offline planner does.

#include <string>
#include <string_view>
#include <vector>

#include "narrate/sim/scenes.hpp"

namespace narrate::sim {

/// What the query asks for, as the judges need it.
struct TaskQuery {
  std::string stack_base = "blue_cube";
  std::vector<std::string> pyramid_base = {"red_cube", "blue_cube"};
  std::string pyramid_top;        ///< the pyramid's top cube when the query names it
  std::vector<std::string> keep;  ///< objects to leave where they were
};

/// Reads `task`'s query against the names of the scene's objects. A cube task's query must say
/// what the judge checks (the stack's base, the pyramid's two base cubes) and name only cubes
/// the scene has; otherwise InputError says what is missing. The kitchen tasks' criteria are
/// fixed, so for them a query the reader cannot read is judged by those criteria alone.
TaskQuery parse_query(Task task, std::string_view query, const std::vector<std::string>& objects);

/// The same against the objects of `scene`.
TaskQuery parse_query(const SceneSpec& scene, std::string_view query);

}  // namespace narrate::sim
