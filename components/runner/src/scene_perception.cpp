#include "narrate/runner/scene_perception.hpp"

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
#include "narrate/perception/scene_estimator.hpp"
#include "narrate/perception/sim_cell.hpp"
#include "narrate/perception/visibility.hpp"
#include "narrate/sim/render.hpp"

namespace narrate::runner {

int frame_ticks_of(const PerceptionOptions& o, double tick_period) {
  if (!(o.frame_period_s > 0.0) || !std::isfinite(o.frame_period_s))
    throw InputError("perception: the frame period must be a time > 0 s, found " +
                     std::to_string(o.frame_period_s));
  if (o.cameras.empty()) throw InputError("perception: no cameras");
  return std::max(1, static_cast<int>(std::lround(o.frame_period_s / tick_period)));
}

sim::RgbImage rgb_image_of(const perception::ColorImage& image, const std::string& what) {
  const bool bgr = image.encoding == "bgr8";
  if (!bgr && image.encoding != "rgb8")
    throw InputError(what + " is " + image.encoding + ", not rgb8 or bgr8");
  const std::size_t row = 3 * static_cast<std::size_t>(image.width);
  const std::size_t step = image.step > 0 ? static_cast<std::size_t>(image.step) : row;
  if (image.width <= 0 || image.height <= 0 || step < row ||
      image.data.size() < step * static_cast<std::size_t>(image.height - 1) + row)
    throw InputError(what + " holds fewer bytes than its size says");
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

language::ChatImage chat_image_of(const perception::ColorImage& image) {
  return {"image/png", sim::encode_png(rgb_image_of(image, "vision: the front camera's image"))};
}

namespace {

perception::CameraCalibration calibration_of(const sim::SceneSpec& scene,
                                             const PerceptionOptions& o, const std::string& camera,
                                             unsigned seed) {
  for (const auto& path : o.calibration_files) {
    perception::CameraCalibration c = perception::read_calibration(path);
    if (c.camera == camera) return c;
  }
  if (!o.calibration_files.empty())
    throw InputError("perception: no calibration file for camera '" + camera + "'");
  return perception::calibrate_scene_camera(scene, camera, perception::default_calibration_board(),
                                            10, seed);
}

std::string calibration_line(const sim::SceneSpec& scene, const perception::CameraCalibration& c) {
  const Eigen::Isometry3d truth = scene.camera(c.camera).world_from_camera;
  const perception::PoseError e = perception::pose_error(c.world_from_camera, truth);
  char line[128];
  std::snprintf(line, sizeof line, "%s: %.2f mm, %.3f deg off the true pose", c.camera.c_str(),
                e.position_m * 1e3, e.rotation_rad * 180.0 / std::numbers::pi);
  return line;
}

std::vector<sim::RobotPosture> postures_of(const sim::SceneSpec& scene,
                                           const std::vector<episode::ArmInput>& in) {
  std::vector<sim::RobotPosture> p;
  for (std::size_t i = 0; i < scene.robots.size() && i < in.size(); ++i)
    p.push_back({scene.robots[i].name,
                 std::vector<double>(in[i].q.data(), in[i].q.data() + in[i].q.size()),
                 in[i].gripper_width});
  return p;
}

// The self-filter removes depth within 1.5 cm of the robot's surface and 2 px of its silhouette:
// the depth noise at 1 m (2.4 mm), a calibration 2 mm off, mixed pixels at its edges.
constexpr double kSelfFilterTolerance_m = 0.015;
// An object the planner is told of this far from the truth is traced (--log-level debug), mm.
constexpr double kTraceError_mm = 6.0;
constexpr double kTraceYawError_deg = 2.0;  // the cubes' target
constexpr int kSelfFilterGrow_px = 2;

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

// ---- ScenePerception -------------------------------------------------------------------------

struct ScenePerception::Impl {
  sim::SceneSpec scene;
  sim::Renderer renderer;  // the robot self-filter's
  PerceptionOptions options;
  double tick_period;
  int frame_ticks;
  perception::SceneEstimator estimator;
  perception::SceneTracker tracker;
  std::vector<episode::ArmObserver> observers;
  std::vector<ArmState> arms;
  long long observed_tick = -1;  // the tick the arms were last observed at
  long long frame_tick = -1;     // the tick of the last frame taken
  std::vector<perception::FrameObservations> latest;
  std::map<std::string, perception::CameraCalibration> calibrations;
  std::vector<double> latency_ms;
  PerceptionScore score;
  PerceptionFigures figures;

  Impl(const sim::SceneSpec& s, const std::vector<episode::ArmSetup>& setups,
       const PerceptionOptions& o, unsigned seed, double tp)
      : scene(s),
        options(o),
        tick_period(tp),
        frame_ticks(frame_ticks_of(o, tp)),
        estimator(perception::cell_from_scene(s)),
        tracker(perception::described_objects(s, estimator.cell()),
                perception::TrackingOptions{.stale_after_s = o.stale_after_s}),
        score(s, estimator.cell()) {
    for (const auto& camera : o.cameras) {
      const perception::CameraCalibration c = calibration_of(s, o, camera, seed);
      estimator.add_camera(c);
      calibrations[camera] = c;
      figures.calibration.push_back(calibration_line(s, c));
    }
    for (const auto& a : setups) {
      observers.emplace_back(a.model);
      ArmState st;
      st.name = a.name;
      st.hand = a.hand;
      arms.push_back(st);
    }
  }

  long long tick_of(double t) const { return std::llround(t / tick_period); }

  // The robot self-filter: each frame without the depth of the robot's own links, rendered from
  // its model at the measured joint state through the calibrated camera (never the simulator's
  // camera pose), so the hand over an object does not join its cluster.
  std::vector<perception::CameraFrame> without_robot(
      const std::vector<episode::ArmInput>& in,
      const std::vector<perception::CameraFrame>& frames) const {
    std::vector<sim::Camera> cameras;
    std::vector<std::size_t> which;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const auto c = calibrations.find(frames[i].camera);
      if (c == calibrations.end() || !frames[i].has_depth()) continue;
      sim::Camera cam;
      cam.name = c->first;
      cam.intrinsics = c->second.info.intrinsics("camera '" + c->first + "'");
      cam.world_from_camera = c->second.world_from_camera;
      if (cam.intrinsics.width != frames[i].depth.width ||
          cam.intrinsics.height != frames[i].depth.height)
        continue;  // validation refuses it
      cameras.push_back(cam);
      which.push_back(i);
    }
    std::vector<perception::CameraFrame> out = frames;
    const auto robot =
        renderer.render_depths(sim::posed_robot_visuals(scene, postures_of(scene, in)), cameras);
    for (std::size_t k = 0; k < which.size(); ++k)
      perception::remove_known_surface(out[which[k]], robot[k].metres, kSelfFilterTolerance_m,
                                       kSelfFilterGrow_px);
    return out;
  }

  // Objects not observed in this instant's frames that something stands in front of in a
  // camera: hidden there, not gone — the other camera may see only a part too small to find
  // (a cube's markers cut by its neighbour). Absent only when no camera has a reason not to
  // see it, or no camera delivers.
  void account_hidden(double t, const std::vector<perception::CameraFrame>& frames) {
    for (const ObjectState& o : tracker.unobserved(t)) {
      for (const auto& f : frames) {
        const auto c = calibrations.find(f.camera);
        if (c != calibrations.end() &&
            perception::visibility(f, c->second, o.position, std::max(0.01, o.size / 2)) ==
                perception::Visibility::Hidden) {
          tracker.hidden(o.name, t);
          break;
        }
      }
    }
  }

  void observe_arms(double t, const std::vector<episode::ArmInput>& in) {
    const long long tick = tick_of(t);
    if (tick == observed_tick) return;  // once per tick: the observers unwrap the yaw
    observed_tick = tick;
    for (std::size_t i = 0; i < observers.size() && i < in.size(); ++i)
      observers[i].observe(in[i].q, in[i].qd, in[i].gripper_width, arms[i]);
  }
};

namespace {

// The yaw an estimate is compared with: a cube's about its axis nearest the vertical (one that
// came to lie on a side face has its own z horizontal).
double truth_yaw(const ObjectState& truth, int symmetry) {
  if (symmetry != 4) return truth.psi;
  const Eigen::Vector4d& q = truth.orientation;  // x, y, z, w
  return perception::cube_yaw(Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix());
}

}  // namespace

PerceptionScore::PerceptionScore(const sim::SceneSpec& scene,
                                 const perception::CellDescription& cell) {
  for (const auto& o : scene.objects)
    if (!o.fixed()) symmetry_[o.name] = perception::yaw_symmetry(cell, o.name);
}

PerceptionScore::PerceptionScore(const sim::SceneSpec& scene)
    : PerceptionScore(scene, perception::cell_from_scene(scene)) {}

void PerceptionScore::add(double t, const std::vector<ObjectState>& planned,
                          const std::vector<ObjectState>& truth) {
  for (const auto& o : planned) {
    if (o.held || !o.parent.empty() || o.stamp != t || o.cameras.empty()) continue;
    for (const auto& g : truth)
      if (g.name == o.name) {
        const auto sym = symmetry_.find(o.name);
        const int symmetry = sym == symmetry_.end() ? 1 : sym->second;
        const double yaw = perception::yaw_error(o.psi, truth_yaw(g, symmetry), symmetry) * 180.0 /
                           std::numbers::pi;
        yaw_error_deg_.push_back(yaw);
        if (yaw > kTraceYawError_deg)
          spdlog::debug(
              "perception t={:.1f} s: {} yaw off by {:.1f} deg (cameras {}, confidence {:.2f})", t,
              o.name, yaw, fmt::join(o.cameras, ","), o.confidence);
        if (yaw >= max_deg_) max_deg_ = yaw, worst_yaw_ = o.name;
        const double e = (o.position - g.position).norm() * 1e3;
        error_mm_.push_back(e);
        if (e > kTraceError_mm)
          spdlog::debug(
              "perception t={:.1f} s: {} off by {:.1f} mm (x, y, z {:.1f}, {:.1f}, {:.1f} mm; "
              "cameras {}, confidence {:.2f})",
              t, o.name, e, 1e3 * (o.position.x() - g.position.x()),
              1e3 * (o.position.y() - g.position.y()), 1e3 * (o.position.z() - g.position.z()),
              fmt::join(o.cameras, ","), o.confidence);
        if (e >= max_mm_) max_mm_ = e, worst_ = o.name;
      }
  }
}

void PerceptionScore::fill(PerceptionFigures& f) const {
  f.error_mm_median = percentile(error_mm_, 0.5);
  f.error_mm_max = max_mm_;
  f.error_samples = static_cast<long>(error_mm_.size());
  f.worst_object = worst_;
  f.yaw_error_deg_median = percentile(yaw_error_deg_, 0.5);
  f.yaw_error_deg_max = max_deg_;
  f.worst_yaw_object = worst_yaw_;
}

ScenePerception::ScenePerception(const sim::SceneSpec& scene,
                                 const std::vector<episode::ArmSetup>& arms,
                                 const PerceptionOptions& options, unsigned seed,
                                 double tick_period)
    : impl_(std::make_unique<Impl>(scene, arms, options, seed, tick_period)) {}
ScenePerception::~ScenePerception() = default;
ScenePerception::ScenePerception(ScenePerception&&) noexcept = default;
ScenePerception& ScenePerception::operator=(ScenePerception&&) noexcept = default;

bool ScenePerception::frame_due(double t) const {
  const long long tick = impl_->tick_of(t);
  return tick % impl_->frame_ticks == 0 && tick != impl_->frame_tick;
}

void ScenePerception::take_frames(double t, const std::vector<episode::ArmInput>& arms,
                                  const std::vector<perception::CameraFrame>& frames,
                                  const std::vector<ObjectState>* truth) {
  Impl& m = *impl_;
  m.frame_tick = m.tick_of(t);
  m.observe_arms(t, arms);
  m.latest = m.estimator.observe_all(frames, m.without_robot(arms, frames));
  for (const auto& o : m.latest) m.latency_ms.push_back(o.marker_ms + o.depth_ms);
  m.tracker.update(m.estimator.fuse(m.latest), m.arms);
  m.account_hidden(t, frames);
  m.figures.frames += static_cast<long>(frames.size());
  if (truth) m.score.add(t, m.tracker.objects(t, m.arms), *truth);
}

std::vector<ObjectState> ScenePerception::objects(double t,
                                                  const std::vector<episode::ArmInput>& arms) {
  impl_->observe_arms(t, arms);
  return impl_->tracker.objects(t, impl_->arms);
}

const std::vector<perception::FrameObservations>& ScenePerception::observations() const {
  return impl_->latest;
}

const std::vector<std::string>& ScenePerception::cameras() const { return impl_->options.cameras; }

PerceptionFigures ScenePerception::figures() const {
  PerceptionFigures f = impl_->figures;
  f.rejected_frames = impl_->estimator.stats().rejected_frames;
  f.latency_ms_median = percentile(impl_->latency_ms, 0.5);
  f.latency_ms_p99 = percentile(impl_->latency_ms, 0.99);
  impl_->score.fill(f);
  return f;
}

}  // namespace narrate::runner
