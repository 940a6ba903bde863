#include "narrate/runner/scene_perception.hpp"

#include "narrate/runner/episode_parts.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>

#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "narrate/core/error.hpp"
#include "narrate/core/statistics.hpp"
#include "narrate/perception/cell_json.hpp"
#include "narrate/perception/scene_estimator.hpp"
#include "narrate/perception/sim_cell.hpp"
#include "narrate/sim/render.hpp"

namespace narrate::runner {

sim::RgbImage rgb_image_of(const perception::ColorImage& image, const std::string& what) {
  const perception::ColorLayout l = perception::color_layout(image, what);
  const bool bgr = l.bgr;
  const std::size_t row = l.row, step = l.step;
  sim::RgbImage rgb;
  rgb.width = image.width;
  rgb.height = image.height;
  rgb.pixels.resize(row * static_cast<std::size_t>(image.height));
  for (int v = 0; v < image.height; ++v) {
    const std::uint8_t* in = image.data.data() + step * static_cast<std::size_t>(v);
    std::uint8_t* out = rgb.pixels.data() + row * static_cast<std::size_t>(v);
    std::copy_n(in, row, out);
    if (bgr)
      for (std::size_t k = 0; k < row; k += 3) std::swap(out[k], out[k + 2]);
  }
  return rgb;
}

namespace {

std::vector<sim::RobotPosture> postures_of(const sim::SceneSpec& scene,
                                           const std::vector<episode::ArmInput>& in) {
  std::vector<sim::RobotPosture> p;
  for (std::size_t i = 0; i < scene.robots.size() && i < in.size(); ++i)
    p.push_back({scene.robots[i].name,
                 std::vector<double>(in[i].q.data(), in[i].q.data() + in[i].q.size()),
                 in[i].gripper_width});
  return p;
}

}  // namespace

// ---- SimCameras ------------------------------------------------------------------------------

struct SimCameras::Impl {
  sim::SceneSpec scene;
  std::vector<std::string> cameras;
  unsigned seed;
  double frame_period;
  sim::Renderer renderer;
};

SimCameras::SimCameras(const sim::SceneSpec& scene, std::vector<std::string> cameras, unsigned seed,
                       double frame_period_s)
    : impl_(std::make_unique<Impl>(
          Impl{scene, std::move(cameras), seed, frame_period_s, sim::Renderer()})) {
  for (const auto& c : impl_->cameras) scene.camera(c);  // throws for a camera the scene lacks
}
SimCameras::~SimCameras() = default;
SimCameras::SimCameras(SimCameras&&) noexcept = default;
SimCameras& SimCameras::operator=(SimCameras&&) noexcept = default;

std::vector<perception::CameraFrame> SimCameras::capture(
    double t, const std::vector<episode::ArmInput>& arms,
    const std::vector<ObjectState>& objects) const {
  const Impl& m = *impl_;
  const auto frame_index = static_cast<std::uint64_t>(std::llround(t / m.frame_period));
  return perception::capture_posed(m.scene, m.renderer, m.cameras, postures_of(m.scene, arms),
                                   objects, m.seed, frame_index, t);
}

// ---- The perception setup of a simulated cell -------------------------------------------------

perception::PerceptionCell perception_cell_of(const sim::SceneSpec& scene) {
  perception::PerceptionCell cell;
  cell.cell = perception::cell_from_scene(scene);
  cell.objects = perception::described_objects(scene, cell.cell);
  return perception::parse_perception_cell(perception::perception_cell_json(cell), "the scene");
}

std::string sim_camera_calibration_yaml(const sim::SceneSpec& scene, const std::string& camera,
                                        unsigned seed) {
  return perception::calibration_yaml(perception::calibrate_scene_camera(
      scene, camera, perception::default_calibration_board(), 10, seed));
}

perception::CameraCalibration sim_camera_calibration(const sim::SceneSpec& scene,
                                                     const std::string& camera, unsigned seed) {
  return perception::parse_calibration(sim_camera_calibration_yaml(scene, camera, seed),
                                       "camera '" + camera + "'");
}

PerceptionSetup perception_setup_of(const sim::SceneSpec& scene, const PerceptionOptions& o,
                                    unsigned seed) {
  PerceptionSetup s;
  s.cell = perception_cell_of(scene);
  const auto files = calibration_files(o.calibration_files);
  for (const auto& camera : o.cameras) {
    if (const auto f = files.find(camera); f != files.end()) {
      s.calibrations.push_back(f->second.calibration);
      continue;
    }
    if (!o.calibration_files.empty())
      throw InputError("perception: no calibration file for camera '" + camera + "'");
    s.calibrations.push_back(sim_camera_calibration(scene, camera, seed));
  }
  s.robot = cell_description(scene);
  return s;
}

std::vector<std::string> calibration_lines(const sim::SceneSpec& scene,
                                           const std::vector<CalibratedCamera>& cameras) {
  std::vector<std::string> lines;
  for (const CalibratedCamera& c : cameras) {
    const sim::Camera* truth = nullptr;
    for (const auto& k : scene.cameras)
      if (k.name == c.camera) truth = &k;
    if (!truth) continue;  // not a camera of the simulated cell: nothing to compare with
    Eigen::Isometry3d believed = Eigen::Isometry3d::Identity();
    believed.linear() =
        Eigen::Quaterniond(c.orientation[3], c.orientation[0], c.orientation[1], c.orientation[2])
            .normalized()
            .toRotationMatrix();
    believed.translation() = Eigen::Vector3d(c.position[0], c.position[1], c.position[2]);
    const perception::PoseError e = perception::pose_error(believed, truth->world_from_camera);
    char line[128];
    std::snprintf(line, sizeof line, "%s: %.2f mm, %.3f deg off the true pose", c.camera.c_str(),
                  e.position_m * 1e3, e.rotation_rad * 180.0 / std::numbers::pi);
    lines.push_back(line);
  }
  return lines;
}

}  // namespace narrate::runner
