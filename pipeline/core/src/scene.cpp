#include "narrate/core/scene.hpp"

#include <cmath>
#include <set>

#include "narrate/core/error.hpp"

namespace narrate {

const ArmState* SceneState::arm(std::string_view name) const {
  for (const auto& a : arms)
    if (a.name == name) return &a;
  return nullptr;
}

ArmState* SceneState::arm(std::string_view name) {
  for (auto& a : arms)
    if (a.name == name) return &a;
  return nullptr;
}

const ObjectState* SceneState::object(std::string_view name) const {
  for (const auto& o : objects)
    if (o.name == name) return &o;
  return nullptr;
}

std::vector<std::string> SceneState::arm_names() const {
  std::vector<std::string> names;
  for (const auto& a : arms) names.push_back(a.name);
  return names;
}

std::vector<std::string> SceneState::object_names() const {
  std::vector<std::string> names;
  for (const auto& o : objects) names.push_back(o.name);
  return names;
}

std::vector<std::string> SceneState::frames_of(std::string_view parent) const {
  std::vector<std::string> names;
  for (const auto& o : objects)
    if (!o.parent.empty() && o.parent == parent) names.push_back(o.name);
  return names;
}

std::string arm_suffix(std::string_view arm) {
  return arm.empty() ? std::string() : "_" + std::string(arm);
}

namespace {

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return s.rfind("__", 0) != 0;
}

bool finite(const Vec3& v) { return v.allFinite(); }

void require(bool ok, const std::string& where, const std::string& what) {
  if (!ok) throw InputError(where + ": " + what);
}

void check_box(const Box& b, const std::string& where) {
  require(finite(b.centre), where + ".centre", "must be finite");
  require(b.half_extents.allFinite() && (b.half_extents.array() >= 0.0).all(),
          where + ".half_extents", "must be finite and >= 0");
}

void check_length(double v, const std::string& where) {
  require(std::isfinite(v) && v >= 0.0, where,
          "must be finite and >= 0, found " + std::to_string(v));
}

void check_geometry(const ObjectGeometry& g, const std::string& where) {
  check_box(g.box, where + ".box");
  check_length(g.rim_height, where + ".rim_height");
  check_length(g.floor_height, where + ".floor_height");
  check_length(g.inner_radius, where + ".inner_radius");
  check_length(g.outer_radius, where + ".outer_radius");
  require(g.inner_radius == 0.0 || g.outer_radius == 0.0 || g.inner_radius <= g.outer_radius,
          where + ".inner_radius", "must not exceed outer_radius");
  require(g.rim_height == 0.0 || g.floor_height <= g.rim_height, where + ".floor_height",
          "must not be above rim_height");
  check_box(g.basin, where + ".basin");
}

}  // namespace

void validate_scene(const SceneState& scene) {
  require(std::isfinite(scene.t), "t", "must be a finite number");
  require(!scene.arms.empty(), "robots", "at least one robot is needed");
  std::set<std::string> arm_names;
  for (std::size_t i = 0; i < scene.arms.size(); ++i) {
    const auto& a = scene.arms[i];
    const std::string where = "robots[" + std::to_string(i) + "]";
    require(a.name.empty() || a.name == "left" || a.name == "right", where + ".name",
            "must be \"\" (single arm), \"left\" or \"right\", found \"" + a.name + "\"");
    require(arm_names.insert(a.name).second, where + ".name", "duplicate robot \"" + a.name + "\"");
    require(finite(a.position), where + ".x", "must be finite");
    require(std::isfinite(a.psi), where + ".psi", "must be finite");
    require(finite(a.x0), where + ".x0", "must be finite");
    require(finite(a.velocity), where + ".dx", "must be finite");
    check_box(a.hand, where + ".hand");
  }
  require(!(arm_names.count("") && arm_names.size() > 1), "robots",
          "a robot named \"\" (single arm) cannot be combined with left/right robots");

  static const std::set<std::string> reserved = {"x",  "psi", "dx", "x0", "t",
                                                 "np", "ca",  "pi", "abs"};
  std::set<std::string> object_names;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const auto& o = scene.objects[i];
    const std::string where = "objects[" + std::to_string(i) + "]";
    require(is_identifier(o.name), where + ".name",
            "must be an identifier (letters, digits, '_'), found \"" + o.name + "\"");
    bool clashes = reserved.count(o.name) > 0;
    for (const auto& arm : arm_names)
      for (const char* base : {"x", "psi", "dx", "x0"})
        if (o.name == std::string(base) + arm_suffix(arm)) clashes = true;
    require(!clashes, where + ".name", "\"" + o.name + "\" is a reserved name of the dialect");
    require(object_names.insert(o.name).second, where + ".name",
            "duplicate object \"" + o.name + "\"");
    require(finite(o.position), where + ".position", "must be finite");
    require(std::isfinite(o.size) && o.size > 0.0, where + ".size",
            "must be > 0, found " + std::to_string(o.size));
    require(std::isfinite(o.psi), where + ".psi", "must be finite");
    const double qn = o.orientation.norm();
    require(o.orientation.allFinite() && std::abs(qn - 1.0) < 1e-3, where + ".orientation",
            "must be a unit quaternion [qx, qy, qz, qw]");
    check_geometry(o.geometry, where + ".geometry");
  }
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const auto& parent = scene.objects[i].parent;
    require(parent.empty() || (parent != scene.objects[i].name && object_names.count(parent)),
            "objects[" + std::to_string(i) + "].parent",
            "\"" + parent + "\" is no other object of the scene");
  }
}

}  // namespace narrate
