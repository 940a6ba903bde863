#include "narrate/sim/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace narrate::sim {

Iso3 Pose::isometry() const {
  Iso3 t = Iso3::Identity();
  t.linear() = orientation.normalized().toRotationMatrix();
  t.translation() = position;
  return t;
}

Pose Pose::from(const Iso3& t) {
  Pose p;
  p.position = t.translation();
  p.orientation = Quat(t.linear()).normalized();
  return p;
}

Pose Pose::operator*(const Pose& other) const {
  Pose p;
  p.position = position + orientation * other.position;
  p.orientation = (orientation * other.orientation).normalized();
  return p;
}

Vec3 Pose::operator*(const Vec3& point) const { return position + orientation * point; }

Pose Pose::inverse() const {
  Pose p;
  p.orientation = orientation.conjugate();
  p.position = -(p.orientation * position);
  return p;
}

double Pose::tilt() const {
  const Vec3 z = orientation * Vec3::UnitZ();
  return std::acos(std::clamp(z.z(), -1.0, 1.0));
}

double Pose::yaw() const {
  const Vec3 x = orientation * Vec3::UnitX();
  return std::atan2(x.y(), x.x());
}

Shape Shape::box(const Vec3& full_extents) {
  Shape s;
  s.kind = ShapeKind::Box;
  s.size = full_extents;
  return s;
}

Shape Shape::cylinder(double radius, double length) {
  Shape s;
  s.kind = ShapeKind::Cylinder;
  s.radius = radius;
  s.length = length;
  return s;
}

Shape Shape::sphere(double radius) {
  Shape s;
  s.kind = ShapeKind::Sphere;
  s.radius = radius;
  return s;
}

namespace {

// Signed volume, centroid and second moments of a closed triangle mesh (divergence theorem over
// tetrahedra from the origin).
struct MeshMoments {
  double volume = 0.0;
  Vec3 centroid = Vec3::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // ∫ r rᵀ dV about the origin
};

MeshMoments mesh_moments(const Mesh& mesh, const Vec3& scale) {
  MeshMoments m;
  const Eigen::Matrix3d canonical =
      (Eigen::Matrix3d() << 2, 1, 1, 1, 2, 1, 1, 1, 2).finished() / 120.0;
  Vec3 first = Vec3::Zero();
  for (const auto& t : mesh.triangles) {
    const Vec3 a = mesh.vertices[t[0]].cwiseProduct(scale);
    const Vec3 b = mesh.vertices[t[1]].cwiseProduct(scale);
    const Vec3 c = mesh.vertices[t[2]].cwiseProduct(scale);
    Eigen::Matrix3d A;
    A.col(0) = a;
    A.col(1) = b;
    A.col(2) = c;
    const double det = A.determinant();
    m.volume += det / 6.0;
    first += det / 24.0 * (a + b + c);
    m.covariance += det * A * canonical * A.transpose();
  }
  if (std::abs(m.volume) > 1e-15) m.centroid = first / m.volume;
  return m;
}

}  // namespace

double Shape::volume() const {
  switch (kind) {
    case ShapeKind::Box:
      return size.x() * size.y() * size.z();
    case ShapeKind::Cylinder:
      return std::numbers::pi * radius * radius * length;
    case ShapeKind::Sphere:
      return 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
    case ShapeKind::Mesh:
      return mesh ? std::abs(mesh_moments(*mesh, scale).volume) : 0.0;
  }
  return 0.0;
}

Vec3 Shape::centroid() const {
  if (kind != ShapeKind::Mesh || !mesh) return Vec3::Zero();
  return mesh_moments(*mesh, scale).centroid;
}

Eigen::Matrix3d Shape::unit_inertia() const {
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  switch (kind) {
    case ShapeKind::Box: {
      const Vec3 s2 = size.cwiseProduct(size);
      I.diagonal() << (s2.y() + s2.z()) / 12.0, (s2.x() + s2.z()) / 12.0, (s2.x() + s2.y()) / 12.0;
      break;
    }
    case ShapeKind::Cylinder: {
      const double side = (3.0 * radius * radius + length * length) / 12.0;
      I.diagonal() << side, side, radius * radius / 2.0;
      break;
    }
    case ShapeKind::Sphere:
      I.diagonal().setConstant(0.4 * radius * radius);
      break;
    case ShapeKind::Mesh: {
      if (!mesh) break;
      const MeshMoments m = mesh_moments(*mesh, scale);
      if (std::abs(m.volume) < 1e-15) break;
      // Second moment about the centroid, per unit volume, turned into an inertia tensor.
      const Eigen::Matrix3d c = m.covariance / m.volume - m.centroid * m.centroid.transpose();
      I = Eigen::Matrix3d::Identity() * c.trace() - c;
      break;
    }
  }
  return I;
}

}  // namespace narrate::sim
