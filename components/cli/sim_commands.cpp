// narrate sim snapshot | sim check | sim thresholds | sim robots: look at a task scene, judge a
// cube state, list the robot models.

#include <algorithm>
#include <cmath>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>

#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/sim/checkers.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/robot_description.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::cli {
namespace {

using nlohmann::json;

std::string task_list() {
  std::string s;
  for (const auto& t : sim::task_names()) s += (s.empty() ? "" : ", ") + t;
  return s;
}

int sim_snapshot(const std::vector<std::string>& args) {
  std::string task_name, out, camera = "viewer", depth_out;
  int seed = 1, width = 960, height = 720, supersample = 2;
  double settle = 0.0;
  ArgParser p("sim snapshot",
              "Builds a task scene from a seed and writes a picture of it (PNG).\n"
              "Tasks: " +
                  task_list() + ". Cameras: viewer (default), front, side, top.");
  p.option("--task", "TASK", "the task scene", &task_name);
  p.option("--seed", "N", "placement seed (default 1, as every other command)", &seed);
  p.option("--out", "FILE.png", "where to write the picture", &out);
  p.option("--camera", "NAME", "which camera (default viewer)", &camera);
  p.option("--width", "PIXELS", "image width (default 960)", &width);
  p.option("--height", "PIXELS", "image height (default 720)", &height);
  p.option("--supersample", "K", "anti-aliasing factor 1-4 (default 2)", &supersample);
  p.option("--settle", "SECONDS", "simulate this long (arms held) before the picture (default 0)",
           &settle);
  p.option("--depth", "FILE.png", "also write the depth image (16-bit, millimetres)", &depth_out);
  p.require("--task");
  p.require("--out");
  if (!p.parse(args)) return kExitOk;
  if (seed < 0) throw UsageError{"--seed must be >= 0"};
  if (width < 16 || width > 4096 || height < 16 || height > 4096)
    throw UsageError{"--width and --height must be in 16..4096"};
  if (supersample < 1 || supersample > 4) throw UsageError{"--supersample must be in 1..4"};
  if (!(settle >= 0.0 && settle <= 60.0)) throw UsageError{"--settle must be in 0..60 seconds"};

  const sim::Task task = sim::parse_task(task_name);
  const sim::SceneSpec scene = sim::make_scene(task, static_cast<std::uint64_t>(seed));
  const sim::Camera cam = scene.camera(camera).resized(width, height);
  sim::World world = sim::build_world(scene);
  if (settle > 0.0) {
    for (const auto& r : world.robot_names()) world.hold(r);
    world.step(static_cast<int>(std::lround(settle / world.time_step())));
  }
  const sim::Renderer renderer;
  const auto shapes = world.visuals();
  sim::write_png(out, renderer.render_color(shapes, cam, supersample));
  if (!depth_out.empty()) sim::write_depth_png(depth_out, renderer.render(shapes, cam).depth);
  std::cout << "wrote " << out << " (" << width << "x" << height << ", task "
            << sim::task_name(task) << ", seed " << seed << ", camera " << camera << ")\n";
  return kExitOk;
}

// ---- sim check
// -----------------------------------------------------------------------------------

std::vector<sim::ObjectPose> parse_poses(const json& list, const std::string& where,
                                         const std::set<std::string>& known) {
  if (!list.is_array()) throw InputError(where + ": expected an array of objects");
  std::vector<sim::ObjectPose> out;
  std::set<std::string> seen;
  std::string valid;
  for (const auto& k : known) valid += (valid.empty() ? "" : ", ") + k;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const json& o = list[i];
    const std::string at = where + "[" + std::to_string(i) + "]";
    if (!o.is_object()) throw InputError(at + ": expected an object");
    if (!o.contains("name") || !o["name"].is_string())
      throw InputError(at + ".name: expected a string");
    const std::string name = o["name"];
    if (!known.count(name))
      throw InputError(at + ".name: unknown object \"" + name + "\" (objects: " + valid + ")");
    if (!seen.insert(name).second) throw InputError(at + ".name: \"" + name + "\" appears twice");
    auto numbers = [&](const char* field, std::size_t n) {
      const std::string f = at + "." + field;
      if (!o.contains(field) || !o[field].is_array() || o[field].size() != n)
        throw InputError(f + ": expected " + std::to_string(n) + " numbers");
      std::vector<double> v;
      for (const auto& x : o[field]) {
        if (!x.is_number()) throw InputError(f + ": expected numbers, found " + x.dump());
        const double d = x.get<double>();
        if (!std::isfinite(d)) throw InputError(f + ": values must be finite");
        v.push_back(d);
      }
      return v;
    };
    sim::ObjectPose pose;
    pose.name = name;
    const auto p = numbers("position", 3);
    pose.pose.position = sim::Vec3(p[0], p[1], p[2]);
    if (o.contains("orientation")) {
      const auto q = numbers("orientation", 4);
      sim::Quat quat(q[3], q[0], q[1], q[2]);
      if (quat.norm() < 1e-6)
        throw InputError(at + ".orientation: not a rotation (zero quaternion)");
      pose.pose.orientation = quat.normalized();
    }
    out.push_back(pose);
  }
  return out;
}

json measures_json(const sim::Verdict& v) {
  json out = json::array();
  for (const auto& m : v.measures) {
    json j{{"name", m.name}, {"value", m.value}, {"ok", m.ok}};
    if (!std::isnan(m.min)) j["min"] = m.min;
    if (!std::isnan(m.max)) j["max"] = m.max;
    out.push_back(j);
  }
  return out;
}

int sim_check(const std::vector<std::string>& args) {
  std::string task_name, query, state_path;
  bool pretty = false;
  ArgParser p(
      "sim check",
      "Judges a static world state of a cube task (objects at rest) and prints JSON:\n"
      "\"success\", the measured quantities with their limits, and the reasons a criterion\n"
      "is unmet. The query decides the base cube, the pyramid's base and \"keep X at its\n"
      "original position\" (default: the paper's query). Exit 0 whatever the verdict.\n"
      "STATE.json: {\"objects\": [{\"name\": \"blue_cube\", \"position\": [x, y, z],\n"
      "\"orientation\": [qx, qy, qz, qw]}, ...], \"initial\": [...same, optional...]}");
  p.option("--task", "stack|pyramid|l", "the cube task", &task_name);
  p.option("--query", "TEXT", "the instruction (default: the paper's query)", &query);
  p.option("--state", "STATE.json", "object poses (- for standard input)", &state_path);
  p.flag("--pretty", "indent the JSON", &pretty);
  p.require("--task");
  p.require("--state");
  if (!p.parse(args)) return kExitOk;
  const sim::Task task = sim::parse_task(task_name);
  if (task != sim::Task::Stack && task != sim::Task::Pyramid && task != sim::Task::L)
    throw InputError("sim check judges the cube tasks (stack, pyramid, l); \"" + task_name +
                     "\" needs a whole episode");
  if (!p.given("--query")) query = sim::default_query(task);
  const sim::SceneSpec scene = sim::make_scene(task, 1);  // the names are every seed's
  const sim::TaskQuery q = sim::parse_query(scene, query);

  const std::string text = state_path == "-"
                               ? std::string(std::istreambuf_iterator<char>(std::cin), {})
                               : read_text_file(state_path);
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(state_path + ": not valid JSON: " + e.what());
  }
  if (!doc.is_object() || !doc.contains("objects"))
    throw InputError(state_path + ": expected {\"objects\": [...]}");
  std::set<std::string> known;
  for (const auto& o : scene.objects)
    if (!o.fixed()) known.insert(o.name);
  sim::StaticState state;
  state.objects = parse_poses(doc["objects"], state_path + ": objects", known);
  if (doc.contains("initial"))
    state.initial = parse_poses(doc["initial"], state_path + ": initial", known);

  const sim::Thresholds th;
  const sim::Verdict v = sim::check_static(task, q, state, th);
  json out{{"task", sim::task_name(task)},
           {"query", query},
           {"success", v.success},
           {"planning_failure", v.planning}};
  if (task == sim::Task::Stack) out["base"] = q.stack_base;
  if (task == sim::Task::Pyramid) out["pyramid_base"] = q.pyramid_base;
  if (task == sim::Task::Pyramid && !q.pyramid_top.empty()) out["pyramid_top"] = q.pyramid_top;
  out["keep"] = q.keep;
  out["measures"] = measures_json(v);
  out["reasons"] = v.reasons;
  json thresholds = json::object();
  for (const auto& [name, value] : th.entries()) thresholds[name] = value;
  out["thresholds"] = thresholds;
  std::cout << out.dump(pretty ? 2 : -1) << "\n";
  return kExitOk;
}

int sim_thresholds(const std::vector<std::string>& args) {
  bool as_json = false;
  ArgParser p("sim thresholds", "Prints every threshold the episode judges use (DESIGN §4).");
  p.flag("--json", "print one JSON object", &as_json);
  if (!p.parse(args)) return kExitOk;
  const sim::Thresholds th;
  if (as_json) {
    json j = json::object();
    for (const auto& [name, value] : th.entries()) j[name] = value;
    std::cout << j.dump() << "\n";
  } else {
    std::cout << th.to_string();
  }
  return kExitOk;
}

const char* joint_type(sim::JointType t) {
  switch (t) {
    case sim::JointType::Revolute:
      return "revolute";
    case sim::JointType::Continuous:
      return "continuous";
    case sim::JointType::Prismatic:
      return "prismatic";
    case sim::JointType::Fixed:
      break;
  }
  return "fixed";
}

// One robot model as `sim robots` shows it: its file, joints, gripper, tool and mass.
json robot_json(const std::string& name, const sim::RobotSpec& spec) {
  const sim::RobotDescription& d = spec.description;
  json arm = json::array();
  for (int j : spec.arm_joints()) {
    const sim::Joint& joint = d.joints[static_cast<std::size_t>(j)];
    json one{{"name", joint.name},
             {"type", joint_type(joint.type)},
             {"velocity", joint.limits.velocity},
             {"effort", joint.limits.effort}};
    if (joint.limits.bounded) {
      one["lower"] = joint.limits.lower;
      one["upper"] = joint.limits.upper;
    }
    arm.push_back(one);
  }
  double mass = 0.0;
  for (const auto& link : d.links)
    if (link.inertial) mass += link.inertial->mass;
  return {{"name", name},
          {"file", d.source},
          {"urdf_robot", d.name},
          {"arm_joints", arm},
          {"finger_joints", spec.finger_joints},
          {"tool_link", spec.tcp_link},
          {"home", spec.home},
          {"mass_kg", mass},
          {"max_grasp_force_n", spec.finger_joints.empty() ? 0.0 : spec.max_grasp_force},
          {"finger_speed_m_s", spec.finger_joints.empty() ? 0.0 : spec.finger_speed}};
}

void print_robot(const json& r) {
  std::cout << r["name"].get<std::string>() << " (" << r["file"].get<std::string>()
            << "): " << r["arm_joints"].size() << " arm joints, ";
  if (r["finger_joints"].empty()) {
    std::cout << "no gripper";
  } else {
    std::cout << "a gripper of " << r["finger_joints"].size() << " fingers ("
              << r["max_grasp_force_n"].get<double>() << " N each)";
  }
  std::cout << ", tool link " << r["tool_link"].get<std::string>() << ", "
            << r["mass_kg"].get<double>() << " kg\n";
  for (const auto& j : r["arm_joints"]) {
    std::cout << "  " << j["name"].get<std::string>() << "  " << j["type"].get<std::string>();
    if (j.contains("lower"))
      std::cout << "  [" << j["lower"].get<double>() << ", " << j["upper"].get<double>() << "]";
    std::cout << "  velocity " << j["velocity"].get<double>() << ", effort "
              << j["effort"].get<double>() << "\n";
  }
}

int sim_robots(const std::vector<std::string>& args) {
  bool as_json = false;
  ArgParser p("sim robots",
              "Lists the robot models shipped in " + sim::robots_dir() +
                  ": each one's file, arm joints with their URDF limits (rad or m, rad/s or "
                  "m/s, N m or N), gripper, tool link and mass.");
  p.flag("--json", "print one JSON object {\"robots\": [...]}", &as_json);
  if (!p.parse(args)) return kExitOk;
  json robots = json::array();
  for (const auto& name : sim::robot_names())
    robots.push_back(robot_json(name, sim::robot_spec(name)));
  if (as_json) {
    std::cout << json{{"robots", robots}}.dump() << "\n";
  } else {
    for (const auto& r : robots) print_robot(r);
  }
  return kExitOk;
}

}  // namespace

void register_sim_commands(Registry& registry) {
  registry.add({{"sim", "robots"}, "list the robot models (URDF) and their joints", sim_robots});
  registry.add({{"sim", "snapshot"}, "write a picture of a task scene (PNG)", sim_snapshot});
  registry.add({{"sim", "check"}, "judge a static cube state; print JSON", sim_check});
  registry.add({{"sim", "thresholds"}, "print the success and failure thresholds", sim_thresholds});
}

}  // namespace narrate::cli
