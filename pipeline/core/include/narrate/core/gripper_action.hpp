#pragma once
// The gripper actions of the Task Planner's plans (paper: open_gripper() / close_gripper()).

namespace narrate {

/// What a gripper should do.
enum class GripperAction { Open, Close };

}  // namespace narrate
