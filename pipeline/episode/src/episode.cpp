#include "narrate/episode/episode.hpp"

#include <cmath>
#include <numbers>

#include "narrate/core/error.hpp"

namespace narrate::episode {

double Statistics::tracking_rms() const {
  return tracking_samples > 0 ? std::sqrt(tracking_sq / tracking_samples) : 0.0;
}

struct Episode::Arm {
  ArmSetup setup;
  tracker::TrajectoryTracker controller;
  tracker::GripperMonitor gripper;
  std::optional<tracker::GripperCommand> pending;
  bool commanded = false;  // the current gripper step commands this arm
  bool have_state = false;
  Vec3 position = Vec3::Zero();
  double yaw = 0.0;  // unwrapped, so the MPC never sees a jump of 2 pi

  explicit Arm(ArmSetup s)
      : setup(std::move(s)), controller(setup.model, setup.tracker), gripper(setup.gripper) {}
};

Episode::Episode(std::vector<ArmSetup> arms, mpc::MpcOptions mpc, Progression progression,
                 double tick_period)
    : tg_(mpc), progression_(progression), tick_(tick_period) {
  if (arms.empty()) throw std::invalid_argument("Episode: no arm");
  if (!(tick_period > 0.0)) throw std::invalid_argument("Episode: tick period must be > 0");
  mpc_every_ = std::max(1, static_cast<int>(std::lround(mpc.dt / tick_period)));
  for (auto& a : arms) {
    names_.push_back(a.name);
    ArmState s;
    s.name = a.name;
    scene_.arms.push_back(s);
    arms_.emplace_back(std::move(a));
  }
}

Episode::~Episode() = default;
Episode::Episode(Episode&&) noexcept = default;
Episode& Episode::operator=(Episode&&) noexcept = default;

void Episode::set_plan(std::vector<Step> steps, Designer designer) {
  steps_ = std::move(steps);
  designer_ = std::move(designer);
  step_ = 0;
  started_ = false;
  finished_ = false;
}

std::vector<Event> Episode::take_events() {
  std::vector<Event> out;
  out.swap(events_);
  return out;
}

void Episode::end_step(double t, const std::string& why) {
  events_.push_back({Event::Kind::StepEnded, t, step_, why});
  ++step_;
}

void Episode::begin_step(double t, const std::function<std::vector<ObjectState>()>& objects) {
  if (step_ >= static_cast<int>(steps_.size())) {
    finished_ = true;
    for (auto& a : arms_) a.controller.hold("plan finished");
    events_.push_back({Event::Kind::Finished, t, step_, "plan finished"});
    return;
  }
  const Step& step = steps_[step_];
  step_t0_ = t;
  ticks_in_step_ = 0;
  small_delta_ = 0;
  for (std::size_t i = 0; i < arms_.size(); ++i) scene_.arms[i].x0 = scene_.arms[i].position;
  events_.push_back({Event::Kind::StepStarted, t, step_, language::describe(step.task)});
  if (step.task.gripper) {
    for (auto& a : arms_) {
      a.controller.hold("gripper action");
      const auto it = step.task.actions.find(a.setup.name);
      a.commanded = it != step.task.actions.end();
      if (a.commanded) a.pending = a.gripper.command(it->second);
    }
    return;
  }
  SceneState s = scene_;
  s.t = t;
  s.objects = objects();
  try {
    const dialect::OdAnswer answer = designer_(step, step_, s);
    const dialect::Formulation f = dialect::compile(answer, dialect::Environment::from_scene(s));
    steps_[step_].od = answer;
    tg_.set_formulation(f, names_);
  } catch (const InputError& e) {
    // No usable formulation (the paper's Cd): the arms hold, the episode ends.
    code_failure_ = true;
    finished_ = true;
    for (auto& a : arms_) a.controller.hold("no usable formulation");
    events_.push_back({Event::Kind::CodeFailure, t, step_, e.what()});
    return;
  }
  solve(t, objects);
}

void Episode::solve(double t, const std::function<std::vector<ObjectState>()>& objects) {
  SceneState s = scene_;
  s.t = t;
  s.objects = objects();
  const mpc::MpcSolution sol = tg_.solve(s);
  ++stats_.solves;
  stats_.solve_times.push_back(sol.solve_time_s);
  if (sol.hold) {
    ++stats_.holds;
    for (auto& a : arms_) a.controller.hold("MPC: " + sol.message);
    events_.push_back({Event::Kind::SolveHold, t, step_, sol.message});
  } else {
    for (std::size_t i = 0; i < arms_.size(); ++i) {
      tracker::ReferencePlan plan;
      plan.t0 = t;
      plan.dt = tg_.options().dt;
      plan.positions.push_back(scene_.arms[i].position);
      plan.yaws.push_back(scene_.arms[i].psi);
      for (const auto& p : sol.arms[i].positions) plan.positions.push_back(p);
      for (double y : sol.arms[i].yaws) plan.yaws.push_back(y);
      if (const std::string why = arms_[i].controller.set_plan(std::move(plan)); !why.empty())
        arms_[i].controller.hold(why);
    }
  }
  // Sub-task progression (paper eq. 8).
  const double elapsed = t - step_t0_;
  if (!sol.hold && sol.objective <= progression_.objective_epsilon) {
    end_step(t, "J <= eps1");
  } else if (!sol.hold && elapsed >= progression_.min_time &&
             std::fabs(sol.objective_delta) <= progression_.delta_epsilon &&
             ++small_delta_ >= progression_.delta_steps) {
    end_step(t, "dJ <= eps2");
  } else if (elapsed >= progression_.max_time) {
    end_step(t, "t - t0 >= t_max");
  } else {
    if (sol.hold || std::fabs(sol.objective_delta) > progression_.delta_epsilon) small_delta_ = 0;
    return;
  }
  begin_step(t, objects);
}

std::vector<ArmOutput> Episode::tick(double t, const std::vector<ArmInput>& in,
                                     const std::function<std::vector<ObjectState>()>& objects) {
  if (in.size() != arms_.size())
    throw std::invalid_argument("Episode::tick: " + std::to_string(in.size()) + " arm states for " +
                                std::to_string(arms_.size()) + " arms");
  // The end-effector states the MPC plans from, from the same model the tracker uses.
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    Arm& a = arms_[i];
    const ArmInput& s = in[i];
    if (s.q.size() != a.setup.model.dof() || !s.q.allFinite() || s.qd.size() != s.q.size() ||
        !s.qd.allFinite())
      continue;  // the tracker refuses it and holds; keep the last good state
    const Eigen::Isometry3d pose = a.setup.model.forward(s.q);
    const double measured = tracker::gripper_yaw(pose.linear());
    if (a.have_state) {
      const double d = std::remainder(measured - a.yaw, 2.0 * std::numbers::pi);
      a.yaw += d;
      stats_.ee_distance += (pose.translation() - a.position).norm();
    } else {
      a.yaw = measured;
    }
    a.position = pose.translation();
    a.have_state = true;
    ArmState& st = scene_.arms[i];
    st.position = a.position;
    st.psi = a.yaw;
    st.velocity = (a.setup.model.jacobian(s.q) * s.qd).head<3>();
    st.gripper_width = s.gripper_width;
    a.gripper.update(t, s.gripper_width);
  }
  scene_.t = t;

  if (!started_) {
    started_ = true;
    begin_step(t, objects);
  } else if (!finished_) {
    const Step& step = steps_[step_];
    if (!step.task.gripper) {
      if (ticks_in_step_ > 0 && ticks_in_step_ % mpc_every_ == 0) solve(t, objects);
    } else {
      bool settled = true;
      for (const auto& a : arms_)
        settled = settled && (!a.commanded || a.gripper.state() != tracker::GraspState::Unknown);
      const double elapsed = t - step_t0_;
      if ((settled && elapsed >= progression_.gripper_min_time) ||
          elapsed >= progression_.gripper_max_time) {
        end_step(t, settled ? "gripper settled" : "gripper time out");
        begin_step(t, objects);
      }
    }
  }
  ++ticks_in_step_;

  std::vector<ArmOutput> out(arms_.size());
  const bool moving =
      !finished_ && step_ < static_cast<int>(steps_.size()) && !steps_[step_].task.gripper;
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    Arm& a = arms_[i];
    const tracker::TrackerOutput o = a.controller.update(t, in[i].q, in[i].qd);
    out[i].torque = o.torque;
    out[i].gripper = a.pending;
    a.pending.reset();
    if (moving && !o.holding) {
      const double e = (o.position - o.reference_position).norm();
      stats_.tracking_sq += e * e;
      ++stats_.tracking_samples;
      stats_.tracking_max = std::max(stats_.tracking_max, e);
    }
  }
  return out;
}

}  // namespace narrate::episode
