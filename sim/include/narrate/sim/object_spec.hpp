#pragma once
// What the world's objects are made of: parts (shapes placed in the object frame), surface
// material, named frames and mass. Movable objects and fixtures share one description.

#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/sim/geometry.hpp"

namespace narrate::sim {

/// One rigid piece of an object, placed in the object frame.
struct ObjectPart {
  std::string name;  ///< e.g. "handle_left"; reported in contacts
  Shape shape;
  Pose pose;
  Appearance appearance;
  bool collides = true;  ///< false: drawn only (e.g. the floor under the table)
};

/// Surface properties used by the contact solver (Bullet multiplies the two bodies' values).
struct SurfaceMaterial {
  double friction = 0.8;
  double rolling_friction = 0.0;
  double spinning_friction = 0.0;
  double restitution = 0.0;
};

/// A named frame on an object (a handle to grasp, the burner centre), in the object frame.
struct ObjectFrame {
  std::string name;
  Pose pose;
  double size = 0.02;       ///< reported to the planner as `<object>_<frame>.size`
  ObjectGeometry geometry;  ///< what the planner is told of its shape (a burner's radius)
};

/// A rigid object: movable when `mass` > 0 (mass spread over the parts by volume), otherwise a
/// fixture (table, stove, sink) that never moves.
struct ObjectSpec {
  std::string name;
  std::vector<ObjectPart> parts;
  double mass = 0.0;
  SurfaceMaterial material;
  Pose pose;          ///< initial pose of the object frame, world
  double size = 0.0;  ///< characteristic size reported to the planner (cube edge, pan diameter)
  std::vector<ObjectFrame> frames;
  ObjectGeometry geometry;  ///< what the planner is told of its shape (box, a pan's rim, a basin)
  bool fixed() const { return mass <= 0.0; }
};

}  // namespace narrate::sim
