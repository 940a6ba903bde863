#include "narrate/language/scene_description.hpp"

#include <cstdio>

#include "scene_text_format.hpp"

namespace narrate::language {
namespace {

namespace key = scene_text;

// Positions to the millimetre (what the prompts always showed).
std::string position(const Vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.3f, %.3f, %.3f]", v.x(), v.y(), v.z());
  return buf;
}

// A length of the geometry to 0.1 mm, without trailing zeros ("0.051", "0.0265", "0").
std::string metres(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  std::string s = buf;
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

std::string lengths(const Vec3& v) {
  return "[" + metres(v.x()) + ", " + metres(v.y()) + ", " + metres(v.z()) + "]";
}

// "; <key>[hx, hy, hz] centred at [x, y, z]" (the centre only when off the frame's origin).
std::string box(std::string_view name, const Box& b) {
  if (!b.described()) return "";
  std::string s = std::string(key::kSegment) + std::string(name) + lengths(b.half_extents);
  if (!b.centre.isZero()) s += std::string(key::kCentredAt) + lengths(b.centre);
  return s;
}

std::string length(std::string_view name, double v) {
  return v > 0.0 ? std::string(key::kSegment) + std::string(name) + metres(v) : "";
}

std::string object_line(const ObjectState& o) {
  char buf[64];
  std::snprintf(buf, sizeof buf, ", size %.3f, psi %.2f", o.size, o.psi);
  std::string s = "- " + o.name + ": " + position(o.position) + buf;
  if (!o.parent.empty()) s += std::string(key::kSegment) + std::string(key::kFrameOf) + o.parent;
  const ObjectGeometry& g = o.geometry;
  s += box(key::kHalfExtents, g.box) + length(key::kRimHeight, g.rim_height) +
       length(key::kFloorHeight, g.floor_height) + length(key::kInnerRadius, g.inner_radius) +
       length(key::kOuterRadius, g.outer_radius) + box(key::kBasin, g.basin);
  return s + "\n";
}

std::string arm_line(const ArmState& a, const std::string& gripper) {
  char buf[48];
  std::snprintf(buf, sizeof buf, ", yaw %.2f, ", a.psi);
  return "- " + (a.name.empty() ? std::string("gripper") : a.name + " gripper") + " at " +
         position(a.position) + buf + gripper + box(key::kHand, a.hand) + "\n";
}

std::string limits_line(const MotionLimits& l) {
  if (l.max_speed <= 0.0 && l.max_yaw_rate <= 0.0) return "";
  std::string s;
  if (l.max_speed > 0.0)
    s += std::string(key::kSpeedLimit) + metres(l.max_speed) + " m/s per axis of each gripper";
  if (l.max_yaw_rate > 0.0)
    s += (s.empty() ? "" : std::string(key::kSegment)) + std::string(key::kYawRateLimit) +
         metres(l.max_yaw_rate) + " rad/s";
  return s + " (the controller keeps them; a formulation need not)\n";
}

}  // namespace

std::string describe_scene(const SceneFacts& f) {
  if (!f.scene) return {};
  std::string s =
      "Objects (position [x, y, z] of the object's frame in m, size in m, yaw psi in rad; "
      "geometry in m in the object's frame, x along psi, heights above the frame):\n";
  for (const auto& o : f.scene->objects) s += object_line(o);
  s += std::string(f.scene->arms.size() > 1 ? "Robots" : "Robot") +
       " (position [x, y, z] of the gripper's tool centre in m, yaw in rad; the hand's box in m "
       "in the gripper frame: x along the yaw, y across the fingers, z down):\n";
  for (std::size_t i = 0; i < f.scene->arms.size(); ++i)
    s += arm_line(f.scene->arms[i], i < f.grippers.size() ? f.grippers[i] : std::string("open"));
  return s + limits_line(f.limits);
}

}  // namespace narrate::language
