#include "narrate/runner/mock_cell.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "narrate/core/error.hpp"

namespace narrate::runner {

// One arm: its plant, what drives it (commanded torques, or holding its posture), its gripper
// and its tool's path.
struct MockCell::Arm {
  std::string name;
  tracker::ArmPlant plant;
  tracker::JointVector tau, held;
  bool holding = true;
  double width, max_width, finger_speed, target;
  Vec3 tcp;
  double path = 0.0;

  Arm(const episode::ArmDescription& d, const tracker::RobotModel& model)
      : name(d.name.empty() ? d.model : d.name),
        plant(model, Eigen::Map<const Eigen::VectorXd>(d.home.data(),
                                                       static_cast<Eigen::Index>(d.home.size()))),
        tau(tracker::JointVector::Zero(model.dof())),
        held(plant.q()),
        width(d.gripper_max_width),
        max_width(d.gripper_max_width),
        finger_speed(d.finger_speed),
        target(d.gripper_max_width),
        tcp(plant.tcp().translation()) {}

  void step(double dt) {
    if (holding) plant.holding_torque(held, tau);
    plant.step(tau, dt);
    // Both fingers move at the finger speed: the opening at twice it.
    const double most = 2.0 * finger_speed * dt;
    width += std::clamp(target - width, -most, most);
    const Vec3 now = plant.tcp().translation();
    path += (now - tcp).norm();
    tcp = now;
  }
};

MockCell::MockCell(const episode::CellDescription& cell, double time_limit, double settle_time)
    : period_(cell.control_period), limit_(time_limit), settle_(settle_time) {
  const std::vector<episode::ArmSetup> setups = episode::arm_setups(cell);  // checks it
  for (std::size_t i = 0; i < setups.size(); ++i)
    arms_.push_back(std::make_unique<Arm>(cell.arms[i], setups[i].model));
}

MockCell::~MockCell() = default;

std::vector<episode::ArmInput> MockCell::inputs() const {
  std::vector<episode::ArmInput> in;
  for (const auto& a : arms_) in.push_back({a->plant.q(), a->plant.qd(), a->width});
  return in;
}

void MockCell::apply(const std::vector<episode::ArmOutput>& out) {
  if (out.size() != arms_.size())
    throw InputError("mock robot: commands for " + std::to_string(out.size()) +
                     " arms, the cell has " + std::to_string(arms_.size()));
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    const Arm& a = *arms_[i];
    if (out[i].torque.size() != a.plant.dof() || !out[i].torque.allFinite())
      throw InputError("mock robot: arm '" + a.name + "': " + std::to_string(out[i].torque.size()) +
                       " torques, or one not finite, for " + std::to_string(a.plant.dof()) +
                       " joints");
  }
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    Arm& a = *arms_[i];
    a.tau = out[i].torque;
    a.holding = false;
    if (out[i].gripper) a.target = std::clamp(out[i].gripper->width, 0.0, a.max_width);
  }
}

void MockCell::hold_arms() {
  for (auto& a : arms_) {
    a->holding = true;
    a->held = a->plant.q();
  }
}

void MockCell::step() {
  for (auto& a : arms_) a->step(period_);
  t_ += period_;
}

bool MockCell::over() const {
  if (t_ >= limit_) return true;
  return finished_at_ >= 0.0 && t_ - finished_at_ >= settle_;
}

void MockCell::mark_finished() {
  if (finished_at_ < 0.0) finished_at_ = t_;
}

RunResult MockCell::result(bool code_failure, bool plan_finished) const {
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  RunResult r;
  r.code_failure = code_failure;
  r.success = plan_finished && !code_failure;
  r.planning_failure = !r.success && !code_failure;
  r.time_s = finished_at_ >= 0.0 ? finished_at_ : t_;
  r.real_time_factor = wall > 0.0 ? t_ / wall : 0.0;
  for (const auto& a : arms_) {
    r.ee_distance_m += a->path;
    r.ee_distance_per_arm_m[a->name] = a->path;
  }
  if (code_failure) r.reasons.push_back("code failure (no usable formulation)");
  if (!plan_finished) r.reasons.push_back("time limit reached");
  return r;
}

}  // namespace narrate::runner
