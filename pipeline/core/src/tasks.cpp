#include "narrate/core/tasks.hpp"

#include <cctype>

#include "narrate/core/error.hpp"

namespace narrate {
namespace {

constexpr Task kTasks[] = {Task::Stack, Task::Pyramid, Task::L,
                           Task::Clean, Task::MoveWet, Task::CookSteak};

}  // namespace

std::string task_name(Task task) {
  switch (task) {
    case Task::Stack:
      return "stack";
    case Task::Pyramid:
      return "pyramid";
    case Task::L:
      return "l";
    case Task::Clean:
      return "clean";
    case Task::MoveWet:
      return "wet";
    case Task::CookSteak:
      return "steak";
  }
  return "?";
}

std::vector<std::string> task_names() {
  std::vector<std::string> out;
  for (Task t : kTasks) out.push_back(task_name(t));
  return out;
}

Task parse_task(std::string_view name) {
  std::string n;
  for (char c : name)
    n += c == '-' ? '_' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (Task t : kTasks)
    if (task_name(t) == n) return t;
  // The paper's longer names are accepted too.
  if (n == "move_wet") return Task::MoveWet;
  if (n == "cook_steak") return Task::CookSteak;
  std::string valid;
  for (const auto& t : task_names()) valid += (valid.empty() ? "" : ", ") + t;
  throw InputError("unknown task '" + std::string(name) + "' (valid tasks: " + valid + ")");
}

std::string default_query(Task task) {
  switch (task) {
    case Task::Stack:
      return "stack all cubes on top of the blue one";
    case Task::Pyramid:
      return "build a pyramid with red and blue cube at the base";
    case Task::L:
      return "write the letter L flat on the table";
    case Task::Clean:
      return "clean the pan with the sponge";
    case Task::MoveWet:
      return "move the sponge to the sink with the left robot but since it's wet make sure not "
             "to drop water using the pan";
    case Task::CookSteak:
      return "cook the steak";
  }
  return "";
}

bool is_dual_arm(Task task) { return task == Task::MoveWet || task == Task::CookSteak; }

}  // namespace narrate
