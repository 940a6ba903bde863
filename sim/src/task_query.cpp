// The judges' reading of a task's query: the shared instruction reader's answer, checked
// against what the task's judge needs.

#include "narrate/sim/task_query.hpp"

#include "narrate/core/error.hpp"
#include "narrate/core/instruction.hpp"

namespace narrate::sim {
namespace {

bool cube_task(Task task) {
  return task == Task::Stack || task == Task::Pyramid || task == Task::L;
}

// The families a task's judge can judge: "put the red cube on the blue cube" builds a stack too.
bool judged_by(Task task, TaskFamily family) {
  switch (task) {
    case Task::Stack:
      return family == TaskFamily::Stack || family == TaskFamily::Put;
    case Task::Pyramid:
      return family == TaskFamily::Pyramid;
    case Task::L:
      return family == TaskFamily::L;
    case Task::Clean:
      return family == TaskFamily::Clean;
    case Task::MoveWet:
      return family == TaskFamily::MoveWet;
    case Task::CookSteak:
      return family == TaskFamily::CookSteak;
  }
  return false;
}

std::string quoted(std::string_view query) { return "the query \"" + std::string(query) + "\""; }

TaskQuery from_instruction(Task task, std::string_view query, const Instruction& in) {
  if (!judged_by(task, in.family))
    throw InputError(quoted(query) + " asks for " + in.describe() + ", not the " + task_name(task) +
                     " task");
  TaskQuery q;
  q.keep = in.keep;
  if (task == Task::Stack) {
    if (in.base.empty())
      throw InputError(quoted(query) +
                       " does not say which cube is the base (e.g. \"on top of the blue one\")");
    q.stack_base = in.base;
  } else if (task == Task::Pyramid) {
    if (in.pyramid_base.size() != 2)
      throw InputError(quoted(query) + " names " + std::to_string(in.pyramid_base.size()) +
                       " cube(s) for the pyramid's base; it needs two (e.g. \"red and blue cube "
                       "at the base\")");
    q.pyramid_base = in.pyramid_base;
    q.pyramid_top = in.top;
  }
  return q;
}

}  // namespace

TaskQuery parse_query(Task task, std::string_view query, const std::vector<std::string>& objects) {
  try {
    return from_instruction(task, query, read_instruction(query, objects));
  } catch (const InstructionError& e) {
    // A cube task's judge needs the query's answer (which base), so it cannot judge without it.
    if (cube_task(task))
      throw InputError("the " + task_name(task) +
                       " task's judge cannot read its query: " + e.what());
    return TaskQuery{};
  }
}

TaskQuery parse_query(const SceneSpec& scene, std::string_view query) {
  std::vector<std::string> names;
  for (const auto& o : scene.objects) {
    names.push_back(o.name);
    for (const auto& f : o.frames) names.push_back(o.name + "_" + f.name);  // as the planner sees
  }
  return parse_query(scene.task, query, names);
}

}  // namespace narrate::sim
