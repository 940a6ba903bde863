#pragma once
// The benchmark's tasks (DESIGN §4) by name, with the paper's query for each: what a person or a
// launch file names, known to every participant without the simulator's scenes.

#include <string>
#include <string_view>
#include <vector>

namespace narrate {

/// The benchmark tasks.
enum class Task { Stack, Pyramid, L, Clean, MoveWet, CookSteak };

/// "stack", "pyramid", "l", "clean", "wet", "steak" ("move_wet" and "cook_steak" also parse).
std::string task_name(Task task);
/// All task names, in the order above.
std::vector<std::string> task_names();
/// Parses a task name (case-insensitive, '-' or '_'); throws InputError listing the valid ones.
Task parse_task(std::string_view name);
/// The paper's query for the task.
std::string default_query(Task task);
/// True for the tasks with two arms.
bool is_dual_arm(Task task);

}  // namespace narrate
