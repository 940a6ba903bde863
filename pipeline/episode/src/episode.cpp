#include "narrate/episode/episode.hpp"

#include <cmath>
#include <numbers>

#include "narrate/core/error.hpp"

namespace narrate::episode {

double Statistics::tracking_rms() const {
  return tracking_samples > 0 ? std::sqrt(tracking_sq / tracking_samples) : 0.0;
}

bool ArmObserver::observe(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double gripper_width,
                          ArmState& out) {
  if (q.size() != model_.dof() || !q.allFinite() || qd.size() != q.size() || !qd.allFinite())
    return false;  // the tracker refuses it and holds; keep the last good state
  const Eigen::Isometry3d pose = model_.forward(q);
  const double measured = tracker::gripper_yaw(pose.linear());
  yaw_ = have_ ? yaw_ + std::remainder(measured - yaw_, 2.0 * std::numbers::pi) : measured;
  have_ = true;
  out.position = pose.translation();
  out.psi = yaw_;
  out.velocity = (model_.jacobian(q) * qd).head<3>();
  out.gripper_width = std::isfinite(gripper_width) ? gripper_width : out.gripper_width;
  return true;
}

struct Episode::Arm {
  ArmSetup setup;
  tracker::TrajectoryTracker controller;
  ArmObserver observer;
  std::optional<tracker::GripperCommand> pending;

  explicit Arm(ArmSetup s)
      : setup(std::move(s)), controller(setup.model, setup.tracker), observer(controller.model()) {}
};

namespace {

std::vector<std::string> names_of(const std::vector<ArmSetup>& arms) {
  std::vector<std::string> n;
  for (const auto& a : arms) n.push_back(a.name);
  return n;
}

std::vector<tracker::GripperConfig> grippers_of(const std::vector<ArmSetup>& arms) {
  std::vector<tracker::GripperConfig> g;
  for (const auto& a : arms) g.push_back(a.gripper);
  return g;
}

}  // namespace

Episode::Episode(std::vector<ArmSetup> arms, mpc::MpcOptions mpc, Progression progression,
                 double tick_period)
    : names_(names_of(arms)), executive_(names_of(arms), grippers_of(arms), progression), tg_(mpc) {
  if (!(tick_period > 0.0)) throw std::invalid_argument("Episode: tick period must be > 0");
  mpc_every_ = std::max(1, static_cast<int>(std::lround(mpc.dt / tick_period)));
  arms_.reserve(arms.size());
  for (auto& a : arms) {
    ArmState s;
    s.name = a.name;
    scene_.arms.push_back(s);
    arms_.emplace_back(std::move(a));
  }
  x0_.assign(arms_.size(), Vec3::Zero());
}

Episode::~Episode() = default;
Episode::Episode(Episode&&) noexcept = default;
Episode& Episode::operator=(Episode&&) noexcept = default;

void Episode::set_plan(std::vector<Step> steps, std::shared_ptr<Designer> designer) {
  executive_.set_plan(std::move(steps), std::move(designer));
}

Statistics Episode::statistics() const {
  Statistics s = stats_;
  s.mpc = executive_.statistics();
  return s;
}

std::vector<ArmOutput> Episode::tick(double t, const std::vector<ArmInput>& in,
                                     const std::function<std::vector<ObjectState>()>& objects) {
  if (in.size() != arms_.size())
    throw std::invalid_argument("Episode::tick: " + std::to_string(in.size()) + " arm states for " +
                                std::to_string(arms_.size()) + " arms");
  if (ticks_ % mpc_every_ == 0) {
    // An MPC tick: observe, decide, solve, hand the plans to the trackers.
    for (std::size_t i = 0; i < arms_.size(); ++i)
      arms_[i].observer.observe(in[i].q, in[i].qd, in[i].gripper_width, scene_.arms[i]);
    scene_.t = t;
    scene_.objects = objects();
    const Decision d = executive_.decide(t, scene_, last_ ? &*last_ : nullptr, last_id_);
    last_.reset();
    if (d.formulation) {
      tg_.set_formulation(*d.formulation->formulation, names_);
      x0_ = d.formulation->x0;
    }
    for (std::size_t i = 0; i < arms_.size(); ++i) {
      if (d.arms[i].gripper) arms_[i].pending = d.arms[i].gripper;
      if (d.arms[i].hold) arms_[i].controller.hold(d.arms[i].reason);
    }
    moving_ = d.solve;
    if (d.solve) {
      SceneState s = scene_;
      for (std::size_t i = 0; i < s.arms.size(); ++i) s.arms[i].x0 = x0_[i];
      last_ = tg_.solve(s);
      last_id_ = d.formulation_id;
      for (std::size_t i = 0; i < arms_.size(); ++i) {
        if (last_->hold) {
          arms_[i].controller.hold("MPC: " + last_->message);
          continue;
        }
        tracker::ReferencePlan plan;
        plan.t0 = t;
        plan.dt = tg_.options().dt;
        plan.positions.push_back(s.arms[i].position);
        plan.yaws.push_back(s.arms[i].psi);
        for (const auto& p : last_->arms[i].positions) plan.positions.push_back(p);
        for (double y : last_->arms[i].yaws) plan.yaws.push_back(y);
        if (const std::string why = arms_[i].controller.set_plan(std::move(plan)); !why.empty())
          arms_[i].controller.hold(why);
      }
    }
  }
  ++ticks_;

  std::vector<ArmOutput> out(arms_.size());
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    Arm& a = arms_[i];
    const tracker::TrackerOutput o = a.controller.update(t, in[i].q, in[i].qd);
    out[i].torque = o.torque;
    out[i].gripper = a.pending;
    a.pending.reset();
    if (moving_ && !o.holding) {
      const double e = (o.position - o.reference_position).norm();
      stats_.tracking_sq += e * e;
      ++stats_.tracking_samples;
      stats_.tracking_max = std::max(stats_.tracking_max, e);
    }
  }
  return out;
}

}  // namespace narrate::episode
