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
    only_keys(r, {"name", "x", "psi", "x0", "dx", "gripper_width"}, source, where);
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
    scene.arms.push_back(arm);
  }
  if (root.contains("objects")) {
    const auto& objects = root["objects"];
    if (!objects.is_array()) fail(source, "objects", "expected an array of objects");
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const std::string where = "objects[" + std::to_string(i) + "]";
      const auto& o = objects[i];
      if (!o.is_object()) fail(source, where, "expected an object, found " + type_name(o));
      only_keys(o, {"name", "position", "size", "psi", "orientation"}, source, where);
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
    root["robots"].push_back({{"name", a.name},
                              {"x", {a.position.x(), a.position.y(), a.position.z()}},
                              {"psi", a.psi},
                              {"x0", {a.x0.x(), a.x0.y(), a.x0.z()}}});
  }
  root["objects"] = json::array();
  for (const auto& o : scene.objects) {
    root["objects"].push_back({{"name", o.name},
                               {"position", {o.position.x(), o.position.y(), o.position.z()}},
                               {"size", o.size},
                               {"psi", o.psi}});
  }
  return root.dump(indent);
}

}  // namespace narrate
