// Trajectory Tracker benchmark: compute time per 1 kHz update (median, p99) and tracking error
// against the model's own forward dynamics over a sequence of MPC-like plans, for every arm
// model shipped (each built from its cell description, as the tracker participant builds it).
// Every tick also times the baseline on the same state: the textbook formula on the model's
// queries (tests/tracker/reference_controller.hpp), with the same effort and rate limits, and
// reports how far its torques are from the tracker's.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "narrate/episode/cell.hpp"
#include "narrate/runner/episode_parts.hpp"
#include "narrate/sim/scenes.hpp"
#include "narrate/tracker/trajectory_tracker.hpp"
#include "tracker/reference_controller.hpp"

using namespace narrate::tracker;

namespace {

// The baseline's effort and torque-rate limits, as the tracker applies them.
struct Limiter {
  const RobotModel& model;
  const TrackerConfig& config;
  Eigen::VectorXd last;
  Eigen::VectorXd apply(Eigen::VectorXd tau) {
    const double step = config.torque_rate_limit * config.period;
    for (int i = 0; i < model.dof(); ++i) {
      const double effort = model.limits()[i].effort;
      tau[i] = std::clamp(std::clamp(tau[i], -effort, effort), last[i] - step, last[i] + step);
    }
    return last = tau;
  }
};

double micros_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

// The circle's centre: ahead of the start along its horizontal direction from the base, lower
// (world frame, as the model gives positions).
Vec3 circle_centre(const Vec3& start, const Vec3& base) {
  Eigen::Vector2d ahead = (start - base).head<2>();
  ahead = ahead.norm() > 1e-6 ? ahead.normalized() : Eigen::Vector2d(1.0, 0.0);
  return start + Vec3(0.14 * ahead.x(), 0.14 * ahead.y(), -0.24);
}

void bench(const std::string& robot) {
  const narrate::episode::CellDescription cell = narrate::runner::cell_description(
      narrate::sim::make_scene(narrate::sim::Task::Stack, 1, robot));
  const auto arms = narrate::episode::arm_setups(cell);
  const narrate::episode::ArmSetup& arm = arms.at(0);
  const RobotModel& m = arm.model;
  TrajectoryTracker tt(m, arm.tracker);
  const std::vector<double>& home = cell.arms.at(0).home;
  Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(home.data(), m.dof());
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(m.dof());
  std::vector<double> times, baseline_times;
  double t = 0.0, sq = 0.0, worst = 0.0, difference = 0.0;
  int n = 0;
  TrackerOutput out = tt.update(t, q, qd);
  Limiter baseline{m, tt.config(), out.torque};
  const Vec3 start = out.position;
  const Vec3 centre = circle_centre(start, cell.arms.at(0).base_position);
  for (int replan = 0; replan < 440; ++replan) {
    // A circle of 12 cm radius at 0.15 m/s with a slowly turning yaw, replanned at 20 Hz,
    // entered from the home pose along a smooth 2 s blend.
    ReferencePlan plan;
    plan.t0 = t;
    for (int k = 0; k <= 15; ++k) {
      const double tk = t + 0.05 * k, a = 0.15 / 0.12 * tk;
      const Vec3 circle =
          centre + Vec3(0.12 * std::cos(a), 0.12 * std::sin(a), 0.05 * std::sin(0.5 * a));
      const double s = std::min(tk / 2.0, 1.0), blend = s * s * (3 - 2 * s);
      plan.positions.push_back(start + blend * (circle - start));
      plan.yaws.push_back(blend * 0.4 * std::sin(0.3 * tk));
    }
    tt.set_plan(plan);
    for (int tick = 0; tick < 50; ++tick) {
      auto t0 = std::chrono::steady_clock::now();
      out = tt.update(t, q, qd);
      times.push_back(micros_since(t0));
      t0 = std::chrono::steady_clock::now();
      const Eigen::VectorXd before =
          baseline.apply(testing::reference_torque(m, tt.config(), sample(plan, t), q, qd));
      baseline_times.push_back(micros_since(t0));
      difference = std::max(difference, (before - out.torque).cwiseAbs().maxCoeff());
      if (replan >= 40) {  // on the circle
        const double e = (out.position - out.reference_position).norm();
        sq += e * e;
        worst = std::max(worst, e);
        ++n;
      }
      const Eigen::VectorXd qdd = m.forward_dynamics(q, qd, out.torque);
      qd += 0.001 * qdd;
      q += 0.001 * qd;
      t += 0.001;
    }
  }
  const double median = percentile(times, 0.5), rms = std::sqrt(sq / n);
  std::printf(
      "Trajectory Tracker (%s, %d joints, KDL model as the plant, 1 kHz, 22 s on a 12 cm circle "
      "at 0.15 m/s):\n"
      "  compute per update: median %.1f us, p99 %.1f us (target median <= 10 us: %s)\n"
      "  baseline on the same states (textbook formula on the model's queries): median %.1f us, "
      "p99 %.1f us; largest torque difference %.1e N m\n"
      "  tracking error: RMS %.2f mm, max %.2f mm (target RMS <= 5 mm: %s)\n",
      robot.c_str(), m.dof(), median, percentile(times, 0.99), median <= 10.0 ? "met" : "NOT met",
      percentile(baseline_times, 0.5), percentile(baseline_times, 0.99), difference, 1e3 * rms,
      1e3 * worst, rms <= 0.005 ? "met" : "NOT met");
}

}  // namespace

int main() {
  for (const char* robot : {"panda", "ur5e"}) bench(robot);
  return 0;
}
