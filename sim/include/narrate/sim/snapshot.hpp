#pragma once
// One instant of the world as the judges read it: the objects' motions, the grippers and the
// contacts of the last step (with impulses). Plain values, filled by World::snapshot() or by hand.

#include <string>
#include <string_view>
#include <vector>

#include "narrate/sim/geometry.hpp"

namespace narrate::sim {

/// What a contact side belongs to.
enum class BodyKind { Robot, Object, Fixture };

/// One side of a contact: the robot (and link) or the object (and part).
struct ContactSide {
  std::string body;
  std::string part;
  BodyKind kind = BodyKind::Object;
  bool finger = false;  ///< a gripper finger link
};

/// A contact of the last step. Impulses in N s over that step (force = impulse / time step).
struct Contact {
  ContactSide a, b;
  Vec3 position = Vec3::Zero();  ///< world, on b
  Vec3 normal = Vec3::UnitZ();   ///< world, pointing from b to a
  double normal_impulse = 0.0;
  double distance = 0.0;  ///< negative when penetrating, m
};

/// Pose and velocities of one object at one instant.
struct BodyMotion {
  std::string name;
  Pose pose;
  Vec3 linear_velocity = Vec3::Zero();
  Vec3 angular_velocity = Vec3::Zero();
  bool fixed = false;
};

/// One gripper at one instant.
struct GripperSnapshot {
  std::string robot;
  Pose tcp;
  double width = 0.0;
  double target_width = 0.0;
  std::vector<std::string> finger_links;
};

/// Everything the episode judges need from one step.
struct Snapshot {
  double t = 0.0;
  std::vector<BodyMotion> objects;
  std::vector<GripperSnapshot> grippers;
  std::vector<Contact> contacts;
  const BodyMotion* object(std::string_view name) const;
};

}  // namespace narrate::sim
