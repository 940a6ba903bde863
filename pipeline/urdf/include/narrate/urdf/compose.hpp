#pragma once
// One URDF for a whole robot cell, as ROS 2's robot_state_publisher takes it on
// /robot_description: several robots' URDFs under one `world` link. Plain values only: the XML
// parser stays in the .cpp.

#include <array>
#include <string>
#include <vector>

#include "narrate/urdf/validator.hpp"

namespace narrate {

/// One robot of a cell: its URDF text, the prefix its names get, and where its root stands.
struct PlacedUrdf {
  std::string xml;
  UrdfOrigin origin;   ///< names the text in messages; where its meshes are
  std::string prefix;  ///< put before every link, joint and material name ("left_")
  std::array<double, 3> position{0.0, 0.0, 0.0};          ///< the root link in the world, m
  std::array<double, 4> orientation{0.0, 0.0, 0.0, 1.0};  ///< unit quaternion (x, y, z, w)
};

/// A URDF named `name` whose root link is `world`: each robot's links, joints and materials
/// with its prefix (the joints' parent, child and mimic references with them), and a fixed
/// joint `world_to_<prefix><root>` placing each robot's root link at its pose (the quaternion
/// as URDF's roll, pitch, yaw). Elements that are not links, joints or materials
/// (transmissions, simulator extensions) are left out: the cell's URDF describes kinematics,
/// dynamics and shapes. Every text is checked by the one URDF validator first; the result is
/// checked again, its meshes against the first robot's origin (so meshes given relative to
/// different directories need package:// or absolute paths), and two robots whose prefixed
/// names collide are refused. Throws InputError.
std::string compose_cell_urdf(const std::string& name, const std::vector<PlacedUrdf>& robots);

/// `arm` with `tool` attached: the tool's links, joints and materials added as they are, and a
/// fixed joint `<parent_link>_to_<tool root>` fixing the tool's root link to the arm's
/// `parent_link` (a gripper at a flange). The robot keeps the arm's name. Both texts are checked
/// by the one URDF validator, and the result again (a name the two share is refused). Throws
/// InputError naming the text and the element.
std::string attach_urdf(const PlacedUrdf& arm, const std::string& parent_link,
                        const PlacedUrdf& tool);

}  // namespace narrate
