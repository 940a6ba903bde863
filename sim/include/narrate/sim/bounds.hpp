#pragma once
// Bounding boxes the planner is told (narrate::Box): of an object's solid parts in its frame,
// and of a robot's hand in its tool frame. Computed from the shapes the simulator builds, so the
// scene description carries the simulator's geometry as data.

#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/sim/world.hpp"

namespace narrate::sim {

/// The box around the colliding parts of an object, in the object frame (empty: no parts).
Box parts_box(const std::vector<ObjectPart>& parts);

/// The hand's box in the TCP frame: the first link at or above the TCP (through fixed joints)
/// with collision shapes, and the links fixed below it; fingers (movable joints) excluded.
/// Empty when the robot has no TCP link or no such shapes.
Box hand_box(const RobotSpec& spec);

}  // namespace narrate::sim
