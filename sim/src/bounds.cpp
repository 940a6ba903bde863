#include "narrate/sim/bounds.hpp"

#include <array>
#include <limits>

namespace narrate::sim {
namespace {

// An axis-aligned box grown point by point.
struct Extent {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  void add(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Box box() const {
    if (!(lo.array() <= hi.array()).all()) return {};
    return {0.5 * (lo + hi), 0.5 * (hi - lo)};
  }
};

// The shape's corners (its own axis-aligned box; a mesh's vertices), placed by `pose`.
void add_shape(const Shape& s, const Pose& pose, Extent& e) {
  if (s.kind == ShapeKind::Mesh) {
    if (s.mesh)
      for (const auto& v : s.mesh->vertices) e.add(pose * Vec3(v.cwiseProduct(s.scale)));
    return;
  }
  const Vec3 half = s.kind == ShapeKind::Box        ? Vec3(0.5 * s.size)
                    : s.kind == ShapeKind::Cylinder ? Vec3(s.radius, s.radius, 0.5 * s.length)
                                                    : Vec3::Constant(s.radius);
  for (int corner = 0; corner < 8; ++corner)
    e.add(pose * Vec3((corner & 1 ? 1 : -1) * half.x(), (corner & 2 ? 1 : -1) * half.y(),
                      (corner & 4 ? 1 : -1) * half.z()));
}

// The link joined to `link` by a fixed joint above it, or -1.
int fixed_parent(const RobotDescription& d, int link) {
  const int j = d.links[static_cast<std::size_t>(link)].parent_joint;
  return j >= 0 && !d.joints[static_cast<std::size_t>(j)].movable()
             ? d.joints[static_cast<std::size_t>(j)].parent_link
             : -1;
}

// Adds the collision shapes of `link` and of the links fixed below it; `pose`: link in the box's
// frame.
void add_rigid(const RobotDescription& d, int link, const Pose& pose, Extent& e) {
  const Link& l = d.links[static_cast<std::size_t>(link)];
  for (const auto& c : l.collisions) add_shape(c.shape, pose * c.origin, e);
  for (int j : l.child_joints) {
    const Joint& joint = d.joints[static_cast<std::size_t>(j)];
    if (!joint.movable()) add_rigid(d, joint.child_link, pose * joint.origin, e);
  }
}

}  // namespace

Box parts_box(const std::vector<ObjectPart>& parts) {
  Extent e;
  for (const auto& p : parts)
    if (p.collides) add_shape(p.shape, p.pose, e);
  return e.box();
}

Box hand_box(const RobotSpec& spec) {
  const RobotDescription& d = spec.description;
  int link = d.link_index(spec.tcp_link);
  Pose link_in_tcp;  // identity
  while (link >= 0 && d.links[static_cast<std::size_t>(link)].collisions.empty()) {
    const int up = fixed_parent(d, link);
    if (up < 0) return {};
    const Joint& j =
        d.joints[static_cast<std::size_t>(d.links[static_cast<std::size_t>(link)].parent_joint)];
    link_in_tcp = link_in_tcp * j.origin.inverse();
    link = up;
  }
  if (link < 0) return {};
  Extent e;
  add_rigid(d, link, link_in_tcp, e);
  return e.box();
}

}  // namespace narrate::sim
