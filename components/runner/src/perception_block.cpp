#include "narrate/runner/perception_block.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/ranges.h>

#include "narrate/core/error.hpp"
#include "narrate/core/statistics.hpp"
#include "narrate/perception/scene_estimator.hpp"
#include "narrate/perception/scene_tracker.hpp"
#include "narrate/perception/visibility.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/robot_visuals.hpp"

namespace narrate::runner {
namespace {

// The self-filter removes depth within 1.5 cm of the robot's surface and 2 px of its silhouette:
// the depth noise at 1 m (2.4 mm), a calibration 2 mm off, mixed pixels at its edges.
constexpr double kSelfFilterTolerance_m = 0.015;
constexpr int kSelfFilterGrow_px = 2;
// An object the planner is told of this far from the truth is traced (--log-level debug), mm.
constexpr double kTraceError_mm = 6.0;
constexpr double kTraceYawError_deg = 2.0;  // the cubes' target

// One arm as the robot self-filter draws it: its model from the URDF the robot published.
struct DrawnArm {
  std::string who;
  sim::RobotDescription model;
  sim::Pose base;
  std::vector<std::string> fingers;
};

DrawnArm drawn_arm(const episode::ArmDescription& a) {
  DrawnArm d;
  d.who = a.urdf_source();
  try {
    d.model = sim::parse_urdf(a.urdf, ".", a.urdf_source());
  } catch (const InputError& e) {
    throw InputError(std::string("perception's robot self-filter: ") + e.what());
  }
  d.base.position = a.base_position;
  d.base.orientation = a.base_orientation;
  d.fingers = a.finger_joints;
  return d;
}

// The arms' shapes at their measured joint state.
std::vector<sim::VisualShape> arm_shapes(const std::vector<DrawnArm>& arms,
                                         const std::vector<episode::ArmInput>& in) {
  std::vector<sim::VisualShape> out;
  for (std::size_t i = 0; i < arms.size() && i < in.size(); ++i) {
    const std::vector<double> arm_q(in[i].q.data(), in[i].q.data() + in[i].q.size());
    const auto q = sim::movable_positions(arms[i].model, arms[i].fingers, arm_q,
                                          in[i].gripper_width, arms[i].who);
    for (auto& v : sim::robot_visuals(arms[i].model, arms[i].base, q)) out.push_back(std::move(v));
  }
  return out;
}

CalibratedCamera calibrated(const perception::CameraCalibration& c) {
  CalibratedCamera out;
  out.camera = c.camera;
  const Eigen::Vector3d t = c.world_from_camera.translation();
  const Eigen::Quaterniond q(c.world_from_camera.linear());
  for (int i = 0; i < 3; ++i) out.position[i] = t[i];
  out.orientation[0] = q.x(), out.orientation[1] = q.y(), out.orientation[2] = q.z();
  out.orientation[3] = q.w();
  out.reprojection_px = c.reprojection_px;
  return out;
}

// The yaw an estimate is compared with: a cube's about its axis nearest the vertical (one that
// came to lie on a side face has its own z horizontal).
double truth_yaw(const ObjectState& truth, int symmetry) {
  if (symmetry != 4) return truth.psi;
  const Eigen::Vector4d& q = truth.orientation;  // x, y, z, w
  return perception::cube_yaw(Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix());
}

}  // namespace

std::map<std::string, CalibrationFile> calibration_files(const std::vector<std::string>& paths) {
  std::map<std::string, CalibrationFile> out;
  for (const auto& path : paths) {
    CalibrationFile f{path, read_text_file(path), {}};
    f.calibration = perception::parse_calibration(f.text, path);
    out.emplace(f.calibration.camera, std::move(f));
  }
  return out;
}

// ---- PerceptionScore -------------------------------------------------------------------------

PerceptionScore::PerceptionScore(const std::vector<perception::DescribedObject>& objects) {
  for (const auto& o : objects)
    if (!o.fixed && o.state.parent.empty()) symmetry_[o.state.name] = o.symmetry;
}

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

// ---- ScenePerception -------------------------------------------------------------------------

struct ScenePerception::Impl {
  std::vector<DrawnArm> drawn;  // the robot self-filter's
  sim::Renderer renderer;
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

  Impl(const PerceptionSetup& s, const std::vector<episode::ArmSetup>& setups,
       const PerceptionOptions& o, double tp)
      : options(o),
        tick_period(tp),
        frame_ticks(frame_ticks_of(o, tp)),
        estimator(s.cell.cell),
        tracker(s.cell.objects, perception::TrackingOptions{.stale_after_s = o.stale_after_s}),
        score(s.cell.objects) {
    if (s.calibrations.size() != o.cameras.size())
      throw InputError("perception: " + std::to_string(s.calibrations.size()) +
                       " calibrations for " + std::to_string(o.cameras.size()) + " cameras");
    for (std::size_t i = 0; i < o.cameras.size(); ++i) {
      const perception::CameraCalibration& c = s.calibrations[i];
      if (c.camera != o.cameras[i])
        throw InputError("perception: the calibration of camera '" + c.camera +
                         "' given for camera '" + o.cameras[i] + "'");
      estimator.add_camera(c);
      calibrations[c.camera] = c;
      figures.cameras.push_back(calibrated(c));
    }
    for (const auto& a : s.robot.arms) drawn.push_back(drawn_arm(a));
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
  // its description at the measured joint state through the calibrated camera (never the
  // simulator's camera pose), so the hand over an object does not join its cluster.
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
    const auto robot = renderer.render_depths(arm_shapes(drawn, in), cameras);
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

ScenePerception::ScenePerception(const PerceptionSetup& setup,
                                 const std::vector<episode::ArmSetup>& arms,
                                 const PerceptionOptions& options, double tick_period)
    : impl_(std::make_unique<Impl>(setup, arms, options, tick_period)) {}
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
