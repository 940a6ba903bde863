#include "narrate/episode/stages.hpp"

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

// ---- DecisionStage -------------------------------------------------------------------------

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

DecisionStage::DecisionStage(const std::vector<ArmSetup>& arms, Progression progression)
    : executive_(names_of(arms), grippers_of(arms), progression) {
  for (const auto& a : arms) {
    observers_.emplace_back(a.model);
    ArmState s;
    s.name = a.name;
    s.hand = a.hand;
    scene_.arms.push_back(s);
  }
}

const SceneState& DecisionStage::observe(double t, const std::vector<ArmInput>& arms,
                                         std::vector<ObjectState> objects) {
  if (arms.size() != observers_.size())
    throw std::invalid_argument("DecisionStage: " + std::to_string(arms.size()) +
                                " arm states for " + std::to_string(observers_.size()) + " arms");
  for (std::size_t i = 0; i < arms.size(); ++i)
    observers_[i].observe(arms[i].q, arms[i].qd, arms[i].gripper_width, scene_.arms[i]);
  scene_.t = t;
  scene_.objects = std::move(objects);
  return scene_;
}

const Decision& DecisionStage::decide(double t, const std::vector<ArmInput>& arms,
                                      std::vector<ObjectState> objects,
                                      const mpc::MpcSolution* last, int solved_with) {
  observe(t, arms, std::move(objects));
  decision_ = executive_.decide(t, scene_, last, solved_with);
  return decision_;
}

// ---- PlanningStage -------------------------------------------------------------------------

PlanningStage::PlanningStage(std::vector<std::string> arms, mpc::MpcOptions options)
    : arms_(std::move(arms)), tg_(options), x0_(arms_.size(), Vec3::Zero()) {}

std::optional<mpc::MpcSolution> PlanningStage::plan(const SceneState& scene, const Decision& d) {
  if (scene.arms.size() != arms_.size())
    throw InputError("planning: the scene has " + std::to_string(scene.arms.size()) +
                     " arms, the MPC plans for " + std::to_string(arms_.size()));
  SceneState s = scene;
  if (d.formulation) {
    if (d.formulation->x0.size() != arms_.size())
      throw InputError("planning: formulation " + std::to_string(d.formulation->id) + " has " +
                       std::to_string(d.formulation->x0.size()) + " x0 for " +
                       std::to_string(arms_.size()) + " arms");
    x0_ = d.formulation->x0;
    for (std::size_t i = 0; i < s.arms.size(); ++i) s.arms[i].x0 = x0_[i];
    rejected_ = adopt(*d.formulation, s);
  }
  if (!d.solve) return std::nullopt;
  for (std::size_t i = 0; i < s.arms.size(); ++i) s.arms[i].x0 = x0_[i];
  if (!rejected_.empty()) {
    // Reported as a failed solve: the arms hold, and the executive sends it back to the
    // designer as it does an infeasible first solve.
    mpc::MpcSolution r;
    r.hold = true;
    r.status = mpc::SolveStatus::Failed;
    r.message = rejected_;
    return r;
  }
  return tg_.solve(s);
}

std::string PlanningStage::adopt(const FormulationChange& f, const SceneState& scene) {
  const std::string rejected = "the formulation does not compile: ";
  adopted_.reset();
  if (!f.compile_error.empty()) return rejected + f.compile_error;
  try {
    // Compiled by the designer: taken as it is; else the one compile where the designer leaves
    // it (the MPC participant over DDS).
    std::shared_ptr<const dialect::Formulation> compiled =
        f.compiled ? f.compiled
                   : std::make_shared<const dialect::Formulation>(
                         dialect::compile(f.answer, dialect::Environment::from_scene(scene)));
    tg_.set_formulation(*compiled, arms_);
    adopted_ = std::move(compiled);
  } catch (const InputError& e) {
    return rejected + e.what();
  }
  return {};
}

// ---- TrackingStage -------------------------------------------------------------------------

struct TrackingStage::Arm {
  ArmSetup setup;
  tracker::TrajectoryTracker controller;
  std::optional<tracker::GripperCommand> pending;
  explicit Arm(ArmSetup s) : setup(std::move(s)), controller(setup.model, setup.tracker) {}
};

TrackingStage::TrackingStage(std::vector<ArmSetup> arms) : outputs_(arms.size()) {
  arms_.reserve(arms.size());
  for (std::size_t i = 0; i < arms.size(); ++i) {
    outputs_[i].torque = Eigen::VectorXd::Zero(arms[i].model.dof());
    arms_.emplace_back(std::move(arms[i]));
  }
}
TrackingStage::~TrackingStage() = default;
TrackingStage::TrackingStage(TrackingStage&&) noexcept = default;
TrackingStage& TrackingStage::operator=(TrackingStage&&) noexcept = default;

void TrackingStage::apply(double t, const Decision& d, const SceneState& scene,
                          const mpc::MpcSolution* solution, double dt) {
  if (d.arms.size() != arms_.size() || scene.arms.size() != arms_.size())
    throw InputError("tracking: a decision for " + std::to_string(d.arms.size()) +
                     " arms and a scene with " + std::to_string(scene.arms.size()) +
                     ", the trackers drive " + std::to_string(arms_.size()));
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    if (d.arms[i].gripper) arms_[i].pending = d.arms[i].gripper;
    if (d.arms[i].hold) arms_[i].controller.hold(d.arms[i].reason);
  }
  moving_ = d.solve;
  if (!d.solve || !solution) return;
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    if (solution->hold || i >= solution->arms.size()) {
      arms_[i].controller.hold("MPC: " + solution->message);
      continue;
    }
    tracker::ReferencePlan plan;
    plan.t0 = t;
    plan.dt = dt;
    plan.positions.push_back(scene.arms[i].position);
    plan.yaws.push_back(scene.arms[i].psi);
    for (const auto& p : solution->arms[i].positions) plan.positions.push_back(p);
    for (double y : solution->arms[i].yaws) plan.yaws.push_back(y);
    if (const std::string why = arms_[i].controller.set_plan(std::move(plan)); !why.empty())
      arms_[i].controller.hold(why);
  }
}

void TrackingStage::hold_all(const std::string& reason) {
  moving_ = false;
  for (auto& a : arms_) a.controller.hold(reason);
}

const std::vector<ArmOutput>& TrackingStage::update(double t, const std::vector<ArmInput>& in) {
  if (in.size() != arms_.size())
    throw std::invalid_argument("TrackingStage::update: " + std::to_string(in.size()) +
                                " arm states for " + std::to_string(arms_.size()) + " arms");
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    Arm& a = arms_[i];
    const tracker::TrackerOutput& o = a.controller.update(t, in[i].q, in[i].qd);
    outputs_[i].torque = o.torque;  // same size: copied in place
    outputs_[i].gripper = a.pending;
    a.pending.reset();
    if (moving_ && !o.holding) {
      const double e = (o.position - o.reference_position).norm();
      stats_.tracking_sq += e * e;
      ++stats_.tracking_samples;
      stats_.tracking_max = std::max(stats_.tracking_max, e);
    }
  }
  return outputs_;
}

}  // namespace narrate::episode
