// narrate perception markers | estimate | snapshot | calibrate: the perception library on a
// picture, on a task scene seen by the simulated cameras, and the cameras' calibration.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/perception/calibration.hpp"
#include "narrate/perception/cell_json.hpp"
#include "narrate/perception/markers.hpp"
#include "narrate/perception/scene_estimator.hpp"
#include "narrate/perception/sim_cell.hpp"
#include "narrate/runner/scene_perception.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::cli {
namespace {

using nlohmann::json;
using perception::CameraCalibration;
using perception::CameraFrame;
using perception::FrameObservations;
using perception::SceneEstimate;

constexpr double kDeg = 180.0 / std::numbers::pi;
// The cameras of the cell, as the scenes name them.
const std::vector<std::string> kCameras{"front", "side"};

std::string task_list() {
  std::string s;
  for (const auto& t : sim::task_names()) s += (s.empty() ? "" : ", ") + t;
  return s;
}

json vec_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

std::string fmt(double v, int decimals) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << v;
  return s.str();
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

const perception::CalibrationBoard& board_from(const std::string& path,
                                               perception::CalibrationBoard& storage) {
  if (path.empty()) return perception::default_calibration_board();
  storage = perception::parse_calibration_board(read_text_file(path), path);
  return storage;
}

// ---- perception markers
// ----------------------------------------------------------------------------

int perception_markers(const std::vector<std::string>& args) {
  std::string image_path, info_path;
  double marker_length = 0.0;
  bool as_json = false;
  ArgParser p("perception markers",
              "Finds ArUco markers (DICT_4X4_50) in a picture and prints each one's id, corners\n"
              "and pose in the camera's optical frame (x right, y down, z forward, m). A real\n"
              "photo works. CI.json holds the CameraInfo fields (width, height,\n"
              "distortion_model, d, k, r, p). The marker's printed size comes from\n"
              "--marker-length, else from the marker map; without either a marker has no pose.");
  p.option("--image", "IMG.png", "the colour picture", &image_path);
  p.option("--camera-info", "CI.json", "the camera's CameraInfo as JSON", &info_path);
  p.option("--marker-length", "M", "side of the printed black square, m (default: marker map)",
           &marker_length);
  p.flag("--json", "print a JSON array", &as_json);
  p.require("--image");
  p.require("--camera-info");
  if (!p.parse(args)) return kExitOk;
  if (p.given("--marker-length") && !(marker_length > 0.0 && marker_length < 10.0))
    throw UsageError{"--marker-length must be in (0, 10) m"};
  CameraFrame frame;
  frame.camera = info_path;
  frame.info = perception::parse_camera_info_json(read_text_file(info_path), info_path);
  frame.color = perception::read_color_image(image_path);
  const PinholeIntrinsics k = perception::validate_frame(frame);
  const perception::MarkerDetector detector;
  const auto& map = perception::default_marker_map();
  json out = json::array();
  for (const auto& m : detector.detect(frame.color)) {
    json j;
    j["id"] = m.id;
    j["corners"] = json::array();
    for (const auto& c : m.corners) j["corners"].push_back({c.x(), c.y()});
    const auto* entry = map.find(m.id);
    const double length = marker_length > 0.0 ? marker_length : entry ? entry->marker_length : 0.0;
    const auto pose = perception::square_marker_pose(m, k, length);
    if (pose) {
      const Eigen::Quaterniond q(pose->camera_from_marker.linear());
      j["position"] = vec_json(pose->camera_from_marker.translation());
      j["orientation"] = {q.x(), q.y(), q.z(), q.w()};
    } else {
      j["position"] = nullptr;
      j["orientation"] = nullptr;
    }
    out.push_back(j);
  }
  if (as_json) {
    std::cout << out.dump() << "\n";
    return kExitOk;
  }
  std::cout << out.size() << " marker(s) in " << image_path << "\n";
  for (const auto& j : out) {
    std::cout << "  id " << j["id"].get<int>() << ": corners";
    for (const auto& c : j["corners"])
      std::cout << " (" << fmt(c[0], 1) << ", " << fmt(c[1], 1) << ")";
    if (j["position"].is_null()) {
      std::cout << ", no pose (unknown size: give --marker-length)\n";
    } else {
      std::cout << ", position (" << fmt(j["position"][0], 4) << ", " << fmt(j["position"][1], 4)
                << ", " << fmt(j["position"][2], 4) << ") m\n";
    }
  }
  return kExitOk;
}

// ---- a task scene seen by the calibrated cameras
// -----------------------------------------------------------

// A task scene, its cell description, its calibrated cameras and one noisy frame of each.
struct SceneView {
  sim::SceneSpec scene;
  std::vector<CameraCalibration> calibrations;
  std::vector<CameraFrame> frames;
  std::vector<FrameObservations> observations;
  SceneEstimate estimate;
  double latency_ms = 0.0;
  perception::CellDescription cell;
};

std::vector<CameraCalibration> calibrations_for(const sim::SceneSpec& scene,
                                                const std::vector<std::string>& files,
                                                const perception::CalibrationBoard& board,
                                                std::uint64_t seed) {
  std::vector<CameraCalibration> out;
  if (!files.empty()) {
    for (const auto& f : files) out.push_back(perception::read_calibration(f));
    return out;
  }
  // No files: calibrate each camera from the board now, as `perception calibrate` would.
  for (const auto& cam : kCameras) {
    out.push_back(perception::calibrate_scene_camera(scene, cam, board, 10, seed));
    std::cerr << "calibrated " << cam << " from the board (reprojection "
              << fmt(out.back().reprojection_px, 3) << " px)\n";
  }
  return out;
}

SceneView look(const std::string& task_name, int seed, const std::vector<std::string>& files,
               const std::string& board_path) {
  if (seed < 0) throw UsageError{"--seed must be >= 0"};
  SceneView v;
  v.scene = sim::make_scene(sim::parse_task(task_name), static_cast<std::uint64_t>(seed));
  perception::CalibrationBoard storage;
  v.calibrations = calibrations_for(v.scene, files, board_from(board_path, storage),
                                    static_cast<std::uint64_t>(seed));
  v.cell = perception::cell_from_scene(v.scene);
  perception::SceneEstimator estimator(v.cell);
  for (const auto& c : v.calibrations) estimator.add_camera(c);
  const sim::World world = sim::build_world(v.scene);
  const auto shapes = world.visuals();
  const sim::Renderer renderer;
  for (const auto& c : v.calibrations)
    v.frames.push_back(perception::capture(renderer, shapes, v.scene.camera(c.camera),
                                           static_cast<std::uint64_t>(seed), 0));
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& f : v.frames) v.observations.push_back(estimator.observe(f));
  for (const auto& o : v.observations)
    if (!o.calibration_warning.empty()) std::cerr << "warning: " << o.calibration_warning << "\n";
  v.estimate = estimator.fuse(v.observations);
  v.latency_ms = ms_since(t0);
  return v;
}

int perception_estimate(const std::vector<std::string>& args) {
  std::string task_name, board_path;
  int seed = 1;
  bool as_json = false;
  std::vector<std::string> calibration_files;
  ArgParser p("perception estimate",
              "Renders a task scene with the simulated cameras (front, side: noisy RGB-D),\n"
              "estimates every object from the frames (cubes from their markers, the rest from\n"
              "depth) with the calibrated camera poses, and prints per object the estimate, the\n"
              "truth and the error. Without --calibration each camera is first calibrated from\n"
              "the board on the table. Tasks: " +
                  task_list() + ".");
  p.option("--task", "TASK", "the task scene", &task_name);
  p.option("--seed", "N", "placement and noise seed (default 1)", &seed);
  p.repeated("--calibration", "FILE.yaml", "a camera's calibration (repeat per camera)",
             &calibration_files);
  p.option("--board", "BOARD.yaml", "the calibration board (default: the built-in board)",
           &board_path);
  p.flag("--json", "print one JSON object", &as_json);
  p.require("--task");
  if (!p.parse(args)) return kExitOk;
  const SceneView v = look(task_name, seed, calibration_files, board_path);
  json objects = json::array();
  for (const auto& o : v.scene.objects) {
    if (o.fixed()) continue;
    const int sym = perception::yaw_symmetry(v.cell, o.name);
    const double truth_yaw = perception::wrap_yaw(o.pose.yaw(), sym);
    json j;
    j["name"] = o.name;
    j["truth"] = {{"position", vec_json(o.pose.position)}, {"yaw", truth_yaw}};
    const auto* e = v.estimate.find(o.name);
    if (!e) {
      j["position"] = nullptr;
      j["yaw"] = nullptr;
      j["error_mm"] = nullptr;
      j["yaw_error_deg"] = nullptr;
      j["cameras"] = json::array();
    } else {
      j["position"] = vec_json(e->position);
      j["yaw"] = e->yaw;
      j["error_mm"] = 1000.0 * (e->position - o.pose.position).norm();
      j["yaw_error_deg"] = kDeg * perception::yaw_error(e->yaw, o.pose.yaw(), sym);
      j["cameras"] = e->cameras;
    }
    objects.push_back(j);
  }
  if (as_json) {
    std::cout << json{{"objects", objects}, {"latency_ms", v.latency_ms}}.dump() << "\n";
    return kExitOk;
  }
  std::cout << "task " << sim::task_name(v.scene.task) << ", seed " << seed << "\n";
  std::cout << "object          estimate x, y, z (m)       yaw deg   truth x, y, z (m)          "
               "yaw deg   error mm  yaw err deg  cameras\n";
  for (const auto& j : objects) {
    std::string name = j["name"];
    name.resize(std::max<std::size_t>(name.size(), 15), ' ');
    std::cout << name << " ";
    auto xyz = [](const json& p) {
      return fmt(p[0], 4) + ", " + fmt(p[1], 4) + ", " + fmt(p[2], 4);
    };
    const std::string truth =
        xyz(j["truth"]["position"]) + "   " + fmt(kDeg * j["truth"]["yaw"].get<double>(), 1);
    if (j["position"].is_null()) {
      std::cout << "not found" << std::string(28, ' ') << truth << "\n";
      continue;
    }
    std::string cams;
    for (const auto& c : j["cameras"]) cams += (cams.empty() ? "" : ",") + c.get<std::string>();
    std::cout << xyz(j["position"]) << "   " << std::setw(6)
              << fmt(kDeg * j["yaw"].get<double>(), 1) << "   " << truth << "   " << std::setw(7)
              << fmt(j["error_mm"], 1) << "   " << std::setw(9) << fmt(j["yaw_error_deg"], 2)
              << "   " << cams << "\n";
  }
  std::cout << "latency " << fmt(v.latency_ms, 1) << " ms for " << v.frames.size() << " frames (";
  for (std::size_t i = 0; i < v.observations.size(); ++i)
    std::cout << (i ? "; " : "") << v.observations[i].camera << ": markers "
              << fmt(v.observations[i].marker_ms, 1) << " ms, depth "
              << fmt(v.observations[i].depth_ms, 1) << " ms";
  std::cout << "), unknown markers " << v.estimate.unknown_markers << "\n";
  return kExitOk;
}

int perception_snapshot(const std::vector<std::string>& args) {
  std::string task_name, out, camera = "front", board_path;
  int seed = 1;
  std::vector<std::string> calibration_files;
  ArgParser p("perception snapshot",
              "Writes a camera's noisy image of a task scene with what perception found drawn\n"
              "over it: marker outlines and ids (green: in the marker map, red: unknown), depth\n"
              "clusters (tinted dots), the estimated object frames (x red, y green, z blue).");
  p.option("--task", "TASK", "the task scene", &task_name);
  p.option("--seed", "N", "placement and noise seed (default 1)", &seed);
  p.option("--out", "F.png", "where to write the picture", &out);
  p.option("--camera", "NAME", "front (default) or side", &camera);
  p.repeated("--calibration", "FILE.yaml", "a camera's calibration (repeat per camera)",
             &calibration_files);
  p.option("--board", "BOARD.yaml", "the calibration board (default: the built-in board)",
           &board_path);
  p.require("--task");
  p.require("--out");
  if (!p.parse(args)) return kExitOk;
  const SceneView v = look(task_name, seed, calibration_files, board_path);
  for (std::size_t i = 0; i < v.frames.size(); ++i) {
    if (v.frames[i].camera != camera) continue;
    const perception::ColorImage img = perception::draw_observations(v.frames[i], v.calibrations[i],
                                                                     v.observations[i], v.estimate);
    sim::write_png(out, runner::rgb_image_of(img, "the snapshot of camera " + camera));
    std::cout << "wrote " << out << " (camera " << camera << ", task "
              << sim::task_name(v.scene.task) << ", seed " << seed << ", "
              << v.observations[i].detections.size() << " markers, "
              << v.observations[i].clusters.size() << " classified clusters)\n";
    return kExitOk;
  }
  throw InputError("--camera: no calibrated camera '" + camera + "' (cameras: front, side)");
}

// ---- perception calibrate
// --------------------------------------------------------------------------

int perception_calibrate(const std::vector<std::string>& args) {
  std::string camera, out, task_name = "stack", board_path;
  int seed = 1, frames = 10;
  ArgParser p("perception calibrate",
              "Finds a camera's pose in the world from the calibration board lying on the table\n"
              "at its documented pose (perception/config/calibration_board.yaml): the simulator\n"
              "places the board, renders noisy frames, and the board's markers give the pose by\n"
              "PnP. Prints the calibration's error against the camera's true pose. A calibration\n"
              "whose RMS reprojection error is above the board's bound is refused and not\n"
              "written (exit 1). Without --out the YAML goes to standard output.");
  p.option("--camera", "NAME", "front or side", &camera);
  p.option("--out", "FILE.yaml", "where to write the calibration", &out);
  p.option("--task", "TASK", "the cell to calibrate in (default stack; the cameras are the same)",
           &task_name);
  p.option("--seed", "N", "noise seed (default 1)", &seed);
  p.option("--frames", "N", "frames to average (default 10)", &frames);
  p.option("--board", "BOARD.yaml", "the calibration board (default: the built-in board)",
           &board_path);
  p.require("--camera");
  if (!p.parse(args)) return kExitOk;
  if (seed < 0) throw UsageError{"--seed must be >= 0"};
  if (frames < 1 || frames > 100) throw UsageError{"--frames must be in 1..100"};
  const sim::SceneSpec scene =
      sim::make_scene(sim::parse_task(task_name), static_cast<std::uint64_t>(seed));
  perception::CalibrationBoard storage;
  const perception::CalibrationBoard& board = board_from(board_path, storage);
  CameraCalibration c;
  try {
    c = perception::calibrate_scene_camera(scene, camera, board, frames,
                                           static_cast<std::uint64_t>(seed));
  } catch (const perception::CalibrationRefused& e) {
    std::cerr << "calibration refused, nothing written: " << e.what() << "\n";
    return kExitTaskFailed;
  }
  const auto err =
      perception::pose_error(c.world_from_camera, scene.camera(camera).world_from_camera);
  std::cerr << "camera " << camera << ": " << c.markers << " markers in " << c.frames
            << " frames, RMS reprojection " << fmt(c.reprojection_px, 3) << " px (bound "
            << fmt(board.max_reprojection_px, 2) << "); against the true pose: position "
            << fmt(1000.0 * err.position_m, 2) << " mm, rotation "
            << fmt(kDeg * err.rotation_rad, 3) << " deg\n";
  if (out.empty()) {
    std::cout << perception::calibration_yaml(c);
  } else {
    perception::write_calibration(out, c);
    std::cerr << "wrote " << out << "\n";
  }
  return kExitOk;
}

// ---- perception cell -------------------------------------------------------------------------

int perception_cell(const std::vector<std::string>& args) {
  std::string task_name = "stack", robot = "panda", out;
  int seed = 1;
  ArgParser p("perception cell",
              "Prints what perception looks for in a task's simulated cell, as the simulator\n"
              "latches it on /perception/cell: the marker map, the object models, the fixtures,\n"
              "the workspace and every object (JSON). A real cell's is a file of this form, given\n"
              "to the perception participant with --cell.");
  p.option("--task", "TASK", "the cell's task (default stack)", &task_name);
  p.option("--seed", "N", "placement seed (default 1): the fixtures' poses", &seed);
  p.option("--robot", "NAME", "the arm model (default panda)", &robot);
  p.option("--out", "FILE.json", "where to write it (default: standard output)", &out);
  if (!p.parse(args)) return kExitOk;
  if (seed < 0) throw UsageError{"--seed must be >= 0"};
  const sim::SceneSpec scene =
      sim::make_scene(sim::parse_task(task_name), static_cast<std::uint64_t>(seed), robot);
  const std::string text = perception::perception_cell_json(runner::perception_cell_of(scene));
  if (out.empty()) {
    std::cout << text << "\n";
    return kExitOk;
  }
  std::ofstream f(out);
  if (!(f << text << "\n")) throw InputError("cannot write '" + out + "'");
  std::cerr << "wrote " << out << "\n";
  return kExitOk;
}

}  // namespace

void register_perception_commands(Registry& registry) {
  registry.add({{"perception", "markers"},
                "ArUco markers in a picture: ids, corners, poses",
                perception_markers});
  registry.add({{"perception", "estimate"},
                "estimate a task scene from the simulated cameras; error against the truth",
                perception_estimate});
  registry.add({{"perception", "snapshot"},
                "a camera image with what perception found drawn on it",
                perception_snapshot});
  registry.add({{"perception", "cell"},
                "what perception looks for in a simulated cell (JSON, as /perception/cell)",
                perception_cell});
  registry.add({{"perception", "calibrate"},
                "a camera's pose from the board on the table (YAML)",
                perception_calibrate});
}

}  // namespace narrate::cli
