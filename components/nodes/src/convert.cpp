#include "convert.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "narrate/core/error.hpp"

namespace narrate::nodes {

geometry_msgs::msg::Vector3 to_msg(const Vec3& v) {
  geometry_msgs::msg::Vector3 m;
  m.x(v.x());
  m.y(v.y());
  m.z(v.z());
  return m;
}

Vec3 from_msg(const geometry_msgs::msg::Vector3& v) { return {v.x(), v.y(), v.z()}; }

geometry_msgs::msg::Point point_msg(const Vec3& v) {
  geometry_msgs::msg::Point m;
  m.x(v.x());
  m.y(v.y());
  m.z(v.z());
  return m;
}

Vec3 from_msg(const geometry_msgs::msg::Point& p) { return {p.x(), p.y(), p.z()}; }

namespace {

void stamp(std_msgs::msg::Header& h, double t) {
  const double sec = std::floor(t);
  h.stamp().sec(static_cast<int32_t>(sec));
  h.stamp().nanosec(static_cast<uint32_t>(std::lround((t - sec) * 1e9)) % 1000000000u);
  h.frame_id("world");
}

}  // namespace

namespace {

constexpr std::size_t kMaxArms = 2, kMaxJoints = 16;

void check_arms(std::size_t arms, const char* topic) {
  if (arms > kMaxArms)
    throw InputError(std::string(topic) + ": " + std::to_string(arms) + " arms; at most " +
                     std::to_string(kMaxArms));
}

}  // namespace

narrate_msgs::msg::RobotStates to_msg(unsigned long long tick, double t,
                                      const std::vector<std::string>& arms,
                                      const std::vector<episode::ArmInput>& in) {
  check_arms(in.size(), "/robot/state");
  narrate_msgs::msg::RobotStates s;
  s.tick(tick);
  s.t(t);
  s.arm_count(static_cast<uint32_t>(std::min(arms.size(), in.size())));
  for (std::size_t i = 0; i < in.size(); ++i) {
    const auto n = static_cast<std::size_t>(in[i].q.size());
    if (n > kMaxJoints || in[i].qd.size() != in[i].q.size())
      throw InputError("/robot/state: arm \"" + arms[i] + "\" has " + std::to_string(n) +
                       " joints; at most " + std::to_string(kMaxJoints));
    s.joint_count()[i] = static_cast<uint32_t>(n);
    for (std::size_t j = 0; j < n; ++j) {
      s.joint_positions()[kMaxJoints * i + j] = in[i].q[static_cast<Eigen::Index>(j)];
      s.joint_velocities()[kMaxJoints * i + j] = in[i].qd[static_cast<Eigen::Index>(j)];
    }
    s.gripper_width()[i] = in[i].gripper_width;
  }
  return s;
}

std::vector<episode::ArmInput> from_msg(const narrate_msgs::msg::RobotStates& s,
                                        const std::vector<std::string>& arms,
                                        const std::vector<int>& dofs) {
  if (s.arm_count() != arms.size())
    throw InputError("/robot/state tick " + std::to_string(s.tick()) + ": " +
                     std::to_string(s.arm_count()) + " arms, expected " +
                     std::to_string(arms.size()));
  std::vector<episode::ArmInput> in(arms.size());
  for (std::size_t i = 0; i < arms.size(); ++i) {
    const auto n = s.joint_count()[i];
    if (static_cast<int>(n) != dofs[i])
      throw InputError("/robot/state tick " + std::to_string(s.tick()) + ": arm \"" + arms[i] +
                       "\" has " + std::to_string(n) + " joints, expected " +
                       std::to_string(dofs[i]));
    // Non-finite values pass through: the tracker refuses them and holds (as in one process).
    in[i].q = Eigen::Map<const Eigen::VectorXd>(s.joint_positions().data() + kMaxJoints * i,
                                                static_cast<Eigen::Index>(n));
    in[i].qd = Eigen::Map<const Eigen::VectorXd>(s.joint_velocities().data() + kMaxJoints * i,
                                                 static_cast<Eigen::Index>(n));
    in[i].gripper_width = s.gripper_width()[i];
  }
  return in;
}

namespace {

narrate_msgs::msg::BoxShape box_to_msg(const Box& b) {
  narrate_msgs::msg::BoxShape m;
  m.centre(to_msg(b.centre));
  m.half_extents(to_msg(b.half_extents));
  return m;
}

Box box_from_msg(const narrate_msgs::msg::BoxShape& m) {
  return {from_msg(m.centre()), from_msg(m.half_extents())};
}

narrate_msgs::msg::ObjectGeometry geometry_to_msg(const ObjectGeometry& g) {
  narrate_msgs::msg::ObjectGeometry m;
  m.box(box_to_msg(g.box));
  m.rim_height(g.rim_height);
  m.floor_height(g.floor_height);
  m.inner_radius(g.inner_radius);
  m.outer_radius(g.outer_radius);
  m.basin(box_to_msg(g.basin));
  return m;
}

ObjectGeometry geometry_from_msg(const narrate_msgs::msg::ObjectGeometry& m) {
  ObjectGeometry g;
  g.box = box_from_msg(m.box());
  g.rim_height = m.rim_height();
  g.floor_height = m.floor_height();
  g.inner_radius = m.inner_radius();
  g.outer_radius = m.outer_radius();
  g.basin = box_from_msg(m.basin());
  return g;
}

}  // namespace

narrate_msgs::msg::SceneSample to_msg(unsigned long long tick,
                                      const std::vector<ObjectState>& objects, bool estimated) {
  narrate_msgs::msg::SceneSample s;
  s.tick(tick);
  s.source(estimated ? narrate_msgs::msg::SOURCE_ESTIMATED
                     : narrate_msgs::msg::SOURCE_GROUND_TRUTH);
  for (const auto& o : objects) {
    narrate_msgs::msg::ObjectState m;
    m.name(o.name);
    m.position(to_msg(o.position));
    m.orientation().x(o.orientation[0]);
    m.orientation().y(o.orientation[1]);
    m.orientation().z(o.orientation[2]);
    m.orientation().w(o.orientation[3]);
    m.size(o.size);
    m.yaw(o.psi);
    m.parent(o.parent);
    m.geometry(geometry_to_msg(o.geometry));
    m.stamp_s(o.stamp);
    m.confidence(o.confidence);
    m.cameras(o.cameras);
    m.held(o.held);
    m.stale(o.stale);
    s.objects().push_back(m);
  }
  return s;
}

namespace {

ObjectState object_from_msg(const narrate_msgs::msg::ObjectState& m) {
  ObjectState o;
  o.name = m.name();
  o.position = from_msg(m.position());
  o.orientation = {m.orientation().x(), m.orientation().y(), m.orientation().z(),
                   m.orientation().w()};
  o.size = m.size();
  o.psi = m.yaw();
  o.parent = m.parent();
  o.geometry = geometry_from_msg(m.geometry());
  o.stamp = m.stamp_s();
  o.confidence = m.confidence();
  o.cameras = m.cameras();
  o.held = m.held();
  o.stale = m.stale();
  return o;
}

}  // namespace

std::vector<ObjectState> from_msg(const narrate_msgs::msg::SceneSample& s) {
  std::vector<ObjectState> out;
  for (const auto& m : s.objects()) out.push_back(object_from_msg(m));
  return out;
}

narrate_msgs::msg::Decision to_msg(unsigned long long tick, double t, const episode::Decision& d,
                                   const SceneState& scene) {
  narrate_msgs::msg::Decision m;
  stamp(m.header(), t);
  m.tick(tick);
  m.t(t);
  m.formulation_set(d.formulation.has_value());
  if (d.formulation) m.new_formulation_id(static_cast<uint32_t>(d.formulation->id));
  m.solve(d.solve);
  m.formulation_id(static_cast<uint32_t>(d.formulation_id));
  for (std::size_t i = 0; i < d.arms.size(); ++i) {
    narrate_msgs::msg::ArmDecision a;
    a.arm(i < scene.arms.size() ? scene.arms[i].name : "");
    a.hold(d.arms[i].hold);
    a.reason(d.arms[i].reason);
    a.gripper_set(d.arms[i].gripper.has_value());
    if (d.arms[i].gripper) {
      a.gripper_width(d.arms[i].gripper->width);
      a.gripper_force(d.arms[i].gripper->max_force);
    }
    m.arms().push_back(a);
  }
  m.finished(d.finished);
  for (const auto& a : scene.arms) {
    narrate_msgs::msg::ObservedArm o;
    o.arm(a.name);
    o.position(to_msg(a.position));
    o.psi(a.psi);
    o.velocity(to_msg(a.velocity));
    o.gripper_width(a.gripper_width);
    m.observed().push_back(o);
  }
  m.objects(to_msg(tick, scene.objects).objects());
  return m;
}

episode::Decision decision_from_msg(const narrate_msgs::msg::Decision& m) {
  episode::Decision d;
  d.solve = m.solve();
  d.formulation_id = static_cast<int>(m.formulation_id());
  for (const auto& a : m.arms()) {
    episode::ArmDecision ad;
    ad.hold = a.hold();
    ad.reason = a.reason();
    if (a.gripper_set()) ad.gripper = tracker::GripperCommand{a.gripper_width(), a.gripper_force()};
    d.arms.push_back(ad);
  }
  d.finished = m.finished();
  return d;
}

SceneState scene_from_msg(const narrate_msgs::msg::Decision& m) {
  SceneState s;
  s.t = m.t();
  for (const auto& o : m.observed()) {
    ArmState a;
    a.name = o.arm();
    a.position = from_msg(o.position());
    a.psi = o.psi();
    a.velocity = from_msg(o.velocity());
    a.gripper_width = o.gripper_width();
    s.arms.push_back(a);
  }
  for (const auto& o : m.objects()) s.objects.push_back(object_from_msg(o));
  return s;
}

narrate_msgs::msg::Formulation to_msg(unsigned long long tick, double t,
                                      const episode::FormulationChange& f,
                                      const std::vector<std::string>& arms) {
  narrate_msgs::msg::Formulation m;
  stamp(m.header(), t);
  m.tick(tick);
  m.formulation_id(static_cast<uint32_t>(f.id));
  m.task_text(f.task);
  m.objective(f.answer.objective);
  m.equality_constraints(f.answer.equality_constraints);
  m.inequality_constraints(f.answer.inequality_constraints);
  m.arms(arms);
  for (const auto& x : f.x0) m.x0().push_back(to_msg(x));
  return m;
}

episode::FormulationChange formulation_from_msg(const narrate_msgs::msg::Formulation& m,
                                                const std::vector<std::string>& arms) {
  if (m.x0().size() != arms.size())
    throw InputError("/language/formulation tick " + std::to_string(m.tick()) + ": " +
                     std::to_string(m.x0().size()) + " x0 for " + std::to_string(arms.size()) +
                     " arms");
  episode::FormulationChange f;
  f.id = static_cast<int>(m.formulation_id());
  f.task = m.task_text();
  f.answer.objective = m.objective();
  f.answer.equality_constraints = m.equality_constraints();
  f.answer.inequality_constraints = m.inequality_constraints();
  for (const auto& x : m.x0()) f.x0.push_back(from_msg(x));
  return f;  // uncompiled: the MPC participant's planning stage compiles it
}

narrate_msgs::msg::Trajectory to_msg(unsigned long long tick, int formulation_id, double dt,
                                     const std::vector<std::string>& arms,
                                     const mpc::MpcSolution& s) {
  narrate_msgs::msg::Trajectory m;
  m.tick(tick);
  m.formulation_id(static_cast<uint32_t>(formulation_id));
  m.dt(dt);
  for (std::size_t i = 0; i < s.arms.size(); ++i) {
    narrate_msgs::msg::ArmTrajectory a;
    a.arm(i < arms.size() ? arms[i] : "");
    for (const auto& p : s.arms[i].positions) a.positions().push_back(to_msg(p));
    a.yaws(s.arms[i].yaws);
    for (const auto& v : s.arms[i].velocities) a.velocities().push_back(to_msg(v));
    a.yaw_rates(s.arms[i].yaw_rates);
    m.arms().push_back(a);
  }
  m.objective(s.objective);
  m.objective_delta(s.objective_delta);
  m.status(static_cast<narrate_msgs::msg::SolveStatus>(static_cast<uint32_t>(s.status)));
  m.iterations(static_cast<uint32_t>(s.iterations));
  m.solve_time_s(s.solve_time_s);
  m.hold(s.hold);
  m.stage_objective(s.stage_objective);
  m.max_violation(s.max_violation);
  m.message(s.message);
  return m;
}

mpc::MpcSolution from_msg(const narrate_msgs::msg::Trajectory& m) {
  mpc::MpcSolution s;
  for (const auto& a : m.arms()) {
    mpc::ArmPlan p;
    for (const auto& x : a.positions()) p.positions.push_back(from_msg(x));
    p.yaws = a.yaws();
    for (const auto& v : a.velocities()) p.velocities.push_back(from_msg(v));
    p.yaw_rates = a.yaw_rates();
    s.arms.push_back(std::move(p));
  }
  s.objective = m.objective();
  s.objective_delta = m.objective_delta();
  s.status = static_cast<mpc::SolveStatus>(static_cast<int>(m.status()));
  s.iterations = static_cast<int>(m.iterations());
  s.solve_time_s = m.solve_time_s();
  s.hold = m.hold();
  s.stage_objective = m.stage_objective();
  s.max_violation = m.max_violation();
  s.message = m.message();
  return s;
}

narrate_msgs::msg::JointCommands to_msg(unsigned long long tick,
                                        const std::vector<std::string>& arms,
                                        const std::vector<episode::ArmOutput>& out) {
  check_arms(out.size(), "/tracker/command");
  narrate_msgs::msg::JointCommands m;
  m.tick(tick);
  m.arm_count(static_cast<uint32_t>(out.size()));
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto n = static_cast<std::size_t>(out[i].torque.size());
    if (n > kMaxJoints)
      throw InputError("/tracker/command: arm \"" + arms[i] + "\" has " + std::to_string(n) +
                       " joints");
    m.joint_count()[i] = static_cast<uint32_t>(n);
    for (std::size_t j = 0; j < n; ++j)
      m.torques()[kMaxJoints * i + j] = out[i].torque[static_cast<Eigen::Index>(j)];
    m.gripper_set()[i] = out[i].gripper.has_value();
    if (out[i].gripper) {
      m.gripper_width()[i] = out[i].gripper->width;
      m.gripper_force()[i] = out[i].gripper->max_force;
    }
  }
  return m;
}

std::vector<episode::ArmOutput> from_msg(const narrate_msgs::msg::JointCommands& m,
                                         const std::vector<int>& dofs) {
  if (m.arm_count() != dofs.size())
    throw InputError("/tracker/command tick " + std::to_string(m.tick()) + ": " +
                     std::to_string(m.arm_count()) + " arms, expected " +
                     std::to_string(dofs.size()));
  std::vector<episode::ArmOutput> out(dofs.size());
  for (std::size_t i = 0; i < dofs.size(); ++i) {
    const auto n = m.joint_count()[i];
    if (static_cast<int>(n) != dofs[i])
      throw InputError("/tracker/command tick " + std::to_string(m.tick()) + ": arm " +
                       std::to_string(i) + " has " + std::to_string(n) + " torques, expected " +
                       std::to_string(dofs[i]));
    out[i].torque = Eigen::Map<const Eigen::VectorXd>(m.torques().data() + kMaxJoints * i,
                                                      static_cast<Eigen::Index>(n));
    if (!out[i].torque.allFinite())
      throw InputError("/tracker/command tick " + std::to_string(m.tick()) + ": arm " +
                       std::to_string(i) + " has a non-finite torque");
    if (m.gripper_set()[i])
      out[i].gripper = tracker::GripperCommand{m.gripper_width()[i], m.gripper_force()[i]};
  }
  return out;
}

std::string fault_of(const narrate_msgs::msg::JointCommands& m) {
  const auto& f = m.fault();
  return std::string(f.data(), strnlen(f.data(), f.size()));
}

void set_fault(narrate_msgs::msg::JointCommands& m, const std::string& fault) {
  m.fault().fill('\0');
  std::copy_n(fault.begin(), std::min(fault.size(), m.fault().size() - 1), m.fault().begin());
}

}  // namespace narrate::nodes
