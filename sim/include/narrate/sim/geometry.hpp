#pragma once
// Geometry shared by robots, objects and the renderer: poses, colours and primitive shapes.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>
#include <vector>

namespace narrate::sim {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;
using Iso3 = Eigen::Isometry3d;

/// A rigid placement in the world (or in a parent frame): position in m, unit quaternion.
struct Pose {
  Vec3 position = Vec3::Zero();
  Quat orientation = Quat::Identity();

  Iso3 isometry() const;
  static Pose from(const Iso3& t);
  /// `this * other`: `other` expressed in this frame, returned in the parent frame.
  Pose operator*(const Pose& other) const;
  /// A point given in this frame, in the parent frame.
  Vec3 operator*(const Vec3& point) const;
  Pose inverse() const;
  /// Tilt: the angle between this frame's z axis and the parent's z axis, rad.
  double tilt() const;
  /// Yaw about the parent's z axis of this frame's x axis, rad.
  double yaw() const;
};

/// Linear colour with alpha, components in [0, 1].
struct Rgba {
  double r = 0.7, g = 0.7, b = 0.7, a = 1.0;
};

/// A triangle mesh (vertices in m, counter-clockwise faces seen from outside).
struct Mesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
};

/// Primitive shape kinds; URDF has box, cylinder, sphere and mesh.
enum class ShapeKind { Box, Cylinder, Sphere, Mesh };

/// One shape in some frame: box `size` = full extents; cylinder radius and length (along z);
/// sphere radius; mesh vertices scaled by `scale`.
struct Shape {
  ShapeKind kind = ShapeKind::Box;
  Vec3 size = Vec3::Zero();
  double radius = 0.0;
  double length = 0.0;
  std::shared_ptr<const Mesh> mesh;
  Vec3 scale = Vec3::Ones();
  std::string mesh_file;  ///< where the mesh came from (messages only)

  static Shape box(const Vec3& full_extents);
  static Shape cylinder(double radius, double length);
  static Shape sphere(double radius);
  double volume() const;
  /// Centre of volume in the shape's own frame (the origin, except for meshes).
  Vec3 centroid() const;
  /// Inertia tensor of a solid of unit mass about its own centre, in its own frame.
  Eigen::Matrix3d unit_inertia() const;
};

/// How a visible surface looks: a colour, and optionally an ArUco marker (DICT_4X4_50 id) printed
/// on every face of a box.
struct Appearance {
  Rgba colour;
  int marker_id = -1;
};

/// A shape placed somewhere with its appearance: what the renderer draws.
struct VisualShape {
  Shape shape;
  Pose pose;  ///< world frame
  Appearance appearance;
};

}  // namespace narrate::sim
