#include "narrate/core/scene_json.hpp"

#include <nlohmann/json.hpp>

#include "narrate/core/error.hpp"

namespace narrate {
namespace {

using nlohmann::json;

std::string type_name(const json& j) { return j.type_name(); }

[[noreturn]] void fail(std::string_view source, const std::string& where, const std::string& what) {
  throw InputError(std::string(source) + ": " + where + ": " + what);
}

double number(const json& j, std::string_view source, const std::string& where) {
  if (!j.is_number()) fail(source, where, "expected a number, found " + type_name(j));
  return j.get<double>();
}

Vec3 vec3(const json& j, std::string_view source, const std::string& where) {
  if (!j.is_array() || j.size() != 3)
    fail(source, where,
         "expected an array of 3 numbers, found " +
             (j.is_array() ? "an array of " + std::to_string(j.size()) : type_name(j)));
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = number(j[i], source, where + "[" + std::to_string(i) + "]");
  return v;
}

void only_keys(const json& obj, std::initializer_list<const char*> keys, std::string_view source,
               const std::string& where) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known = false;
    for (const char* k : keys) known = known || it.key() == k;
    if (!known) {
      std::string list;
      for (const char* k : keys) list += std::string(list.empty() ? "" : ", ") + k;
      fail(source, where, "unknown key \"" + it.key() + "\" (expected one of: " + list + ")");
    }
  }
}

const json& object_at(const json& j, std::string_view source, const std::string& where) {
  if (!j.is_object()) fail(source, where, "expected an object, found " + type_name(j));
  return j;
}

double length(const json& j, std::string_view source, const std::string& where) {
  const double v = number(j, source, where);
  if (!(v >= 0.0)) fail(source, where, "must be >= 0 (m), found " + std::to_string(v));
  return v;
}

// {"centre": [x, y, z], "half_extents": [hx, hy, hz]}.
Box box(const json& j, std::string_view source, const std::string& where) {
  only_keys(object_at(j, source, where), {"centre", "half_extents"}, source, where);
  Box b;
  if (j.contains("centre")) b.centre = vec3(j["centre"], source, where + ".centre");
  if (!j.contains("half_extents")) fail(source, where + ".half_extents", "missing");
  b.half_extents = vec3(j["half_extents"], source, where + ".half_extents");
  if (!(b.half_extents.array() >= 0.0).all())
    fail(source, where + ".half_extents", "must be >= 0 (m)");
  return b;
}

ObjectGeometry geometry(const json& j, std::string_view source, const std::string& where) {
  only_keys(object_at(j, source, where),
            {"box", "rim_height", "floor_height", "inner_radius", "outer_radius", "basin"}, source,
            where);
  ObjectGeometry g;
  if (j.contains("box")) g.box = box(j["box"], source, where + ".box");
  if (j.contains("basin")) g.basin = box(j["basin"], source, where + ".basin");
  const std::pair<const char*, double ObjectGeometry::*> lengths[] = {
      {"rim_height", &ObjectGeometry::rim_height},
      {"floor_height", &ObjectGeometry::floor_height},
      {"inner_radius", &ObjectGeometry::inner_radius},
      {"outer_radius", &ObjectGeometry::outer_radius}};
  for (const auto& [key, field] : lengths)
    if (j.contains(key)) g.*field = length(j[key], source, where + "." + key);
  return g;
}

json box_json(const Box& b) {
  return {{"centre", {b.centre.x(), b.centre.y(), b.centre.z()}},
          {"half_extents", {b.half_extents.x(), b.half_extents.y(), b.half_extents.z()}}};
}

json geometry_json(const ObjectGeometry& g) {
  json j = json::object();
  if (g.box.described()) j["box"] = box_json(g.box);
  if (g.rim_height > 0.0) j["rim_height"] = g.rim_height;
  if (g.floor_height > 0.0) j["floor_height"] = g.floor_height;
  if (g.inner_radius > 0.0) j["inner_radius"] = g.inner_radius;
  if (g.outer_radius > 0.0) j["outer_radius"] = g.outer_radius;
  if (g.basin.described()) j["basin"] = box_json(g.basin);
  return j;
}

json vec_json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

SceneState parse_scene_json(std::string_view text, std::string_view source) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(std::string(source) + ": not valid JSON: " + e.what());
  }
  if (!root.is_object()) fail(source, "top level", "expected an object, found " + type_name(root));
  only_keys(root, {"t", "robots", "objects"}, source, "top level");

  SceneState scene;
  if (root.contains("t")) scene.t = number(root["t"], source, "t");
  if (!root.contains("robots") || !root["robots"].is_array())
    fail(source, "robots", "expected an array of robots");
  const auto& robots = root["robots"];
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const std::string where = "robots[" + std::to_string(i) + "]";
    const auto& r = robots[i];
    if (!r.is_object()) fail(source, where, "expected an object, found " + type_name(r));
    only_keys(r, {"name", "x", "psi", "x0", "dx", "gripper_width", "hand"}, source, where);
    ArmState arm;
    if (r.contains("name")) {
      if (!r["name"].is_string()) fail(source, where + ".name", "expected a string");
      arm.name = r["name"].get<std::string>();
    }
    if (!r.contains("x")) fail(source, where + ".x", "missing (the gripper position)");
    arm.position = vec3(r["x"], source, where + ".x");
    if (r.contains("psi")) arm.psi = number(r["psi"], source, where + ".psi");
    arm.x0 = r.contains("x0") ? vec3(r["x0"], source, where + ".x0") : arm.position;
    if (r.contains("dx")) arm.velocity = vec3(r["dx"], source, where + ".dx");
    if (r.contains("gripper_width"))
      arm.gripper_width = number(r["gripper_width"], source, where + ".gripper_width");
    if (r.contains("hand")) arm.hand = box(r["hand"], source, where + ".hand");
    scene.arms.push_back(arm);
  }
  if (root.contains("objects")) {
    const auto& objects = root["objects"];
    if (!objects.is_array()) fail(source, "objects", "expected an array of objects");
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const std::string where = "objects[" + std::to_string(i) + "]";
      const auto& o = objects[i];
      if (!o.is_object()) fail(source, where, "expected an object, found " + type_name(o));
      only_keys(o, {"name", "position", "size", "psi", "orientation", "parent", "geometry"}, source,
                where);
      ObjectState obj;
      if (!o.contains("name") || !o["name"].is_string())
        fail(source, where + ".name", "missing or not a string");
      obj.name = o["name"].get<std::string>();
      if (!o.contains("position")) fail(source, where + ".position", "missing");
      obj.position = vec3(o["position"], source, where + ".position");
      if (!o.contains("size")) fail(source, where + ".size", "missing");
      obj.size = number(o["size"], source, where + ".size");
      if (o.contains("psi")) obj.psi = number(o["psi"], source, where + ".psi");
      if (o.contains("orientation")) {
        const auto& q = o["orientation"];
        if (!q.is_array() || q.size() != 4)
          fail(source, where + ".orientation", "expected [qx, qy, qz, qw]");
        for (int k = 0; k < 4; ++k)
          obj.orientation[k] =
              number(q[k], source, where + ".orientation[" + std::to_string(k) + "]");
      }
      if (o.contains("parent")) {
        if (!o["parent"].is_string()) fail(source, where + ".parent", "expected a string");
        obj.parent = o["parent"].get<std::string>();
      }
      if (o.contains("geometry"))
        obj.geometry = geometry(o["geometry"], source, where + ".geometry");
      scene.objects.push_back(obj);
    }
  }
  try {
    validate_scene(scene);
  } catch (const InputError& e) {
    throw InputError(std::string(source) + ": " + e.what());
  }
  return scene;
}

std::string scene_to_json(const SceneState& scene, int indent) {
  json root;
  root["t"] = scene.t;
  root["robots"] = json::array();
  for (const auto& a : scene.arms) {
    json r = {
        {"name", a.name},       {"x", vec_json(a.position)},  {"psi", a.psi},
        {"x0", vec_json(a.x0)}, {"dx", vec_json(a.velocity)}, {"gripper_width", a.gripper_width}};
    if (a.hand.described()) r["hand"] = box_json(a.hand);
    root["robots"].push_back(r);
  }
  root["objects"] = json::array();
  for (const auto& o : scene.objects) {
    const auto& q = o.orientation;
    json j = {{"name", o.name},
              {"position", vec_json(o.position)},
              {"size", o.size},
              {"psi", o.psi},
              {"orientation", {q[0], q[1], q[2], q[3]}}};
    if (!o.parent.empty()) j["parent"] = o.parent;
    if (o.geometry.described()) j["geometry"] = geometry_json(o.geometry);
    root["objects"].push_back(j);
  }
  return root.dump(indent);
}

}  // namespace narrate
