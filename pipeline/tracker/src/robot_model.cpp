#include "narrate/tracker/robot_model.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>

#include <algorithm>
#include <mutex>

#include "narrate/core/error.hpp"
#include "narrate/urdf/validator.hpp"

namespace narrate::tracker {
namespace {

KDL::Vector kdl(const urdf::Vector3& v) { return KDL::Vector(v.x, v.y, v.z); }
KDL::Rotation kdl(const urdf::Rotation& r) { return KDL::Rotation::Quaternion(r.x, r.y, r.z, r.w); }
KDL::Frame kdl(const urdf::Pose& p) { return KDL::Frame(kdl(p.rotation), kdl(p.position)); }
KDL::Frame kdl(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d r = t.linear();
  return KDL::Frame(KDL::Rotation(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0),
                                  r(2, 1), r(2, 2)),
                    KDL::Vector(t.translation().x(), t.translation().y(), t.translation().z()));
}
Eigen::Isometry3d eigen(const KDL::Frame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    t.translation()[i] = f.p[i];
    for (int j = 0; j < 3; ++j) t.linear()(i, j) = f.M(i, j);
  }
  return t;
}

// The link's inertia in KDL form (the validator has checked it is physical).
KDL::RigidBodyInertia inertia(const urdf::Link& link) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& in = *link.inertial;
  Eigen::Matrix3d i;
  i << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  // URDF gives the tensor about the centre of mass in the inertial frame; KDL wants it about
  // the centre of mass in the link frame.
  const Eigen::Quaterniond q(in.origin.rotation.w, in.origin.rotation.x, in.origin.rotation.y,
                             in.origin.rotation.z);
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  const Eigen::Matrix3d ic = r * i * r.transpose();
  return KDL::RigidBodyInertia(
      in.mass, kdl(in.origin.position),
      KDL::RotationalInertia(ic(0, 0), ic(1, 1), ic(2, 2), ic(0, 1), ic(0, 2), ic(1, 2)));
}

// The immutable description every copy of a model shares.
struct Description {
  ChainSpec spec;
  KDL::Chain chain;
  std::vector<std::string> names;
  std::vector<JointLimits> limits;
  KDL::Frame world_to_base, tip_to_tcp;
  KDL::Vector gravity;  // in the base frame
  Eigen::Matrix3d base_rotation;
};

// KDL solvers and their scratch for one user, made once and reused by every evaluation. The
// solvers keep a reference to the description's chain, which outlives them.
class Workspace {
 public:
  explicit Workspace(const Description& d)
      : d_(d),
        dyn_(d.chain, d.gravity),
        rne_(d.chain, d.gravity),
        q_(d.chain.getNrOfJoints()),
        qd_(d.chain.getNrOfJoints()),
        zero_(d.chain.getNrOfJoints()),
        out_(d.chain.getNrOfJoints()),
        mass_(d.chain.getNrOfJoints()),
        no_wrenches_(d.chain.getNrOfSegments(), KDL::Wrench::Zero()),
        unit_twists_(d.chain.getNrOfJoints()),
        twist_points_(d.chain.getNrOfJoints()) {}

  int dof() const { return static_cast<int>(d_.chain.getNrOfJoints()); }

  void check(const Eigen::Ref<const Eigen::VectorXd>& v) const {
    if (v.size() != dof())
      throw std::invalid_argument("RobotModel: expected " + std::to_string(dof()) +
                                  " joint values, got " + std::to_string(v.size()));
  }

  // One pass over the chain: the TCP's world pose and, when asked, its Jacobian. Each moving
  // joint's unit twist is taken in the base frame at the end of its segment, then moved to the
  // TCP once the TCP is known (KDL's JntToJac moves every column at every segment instead).
  Eigen::Isometry3d kinematics(const Eigen::Ref<const Eigen::VectorXd>& q, TaskJacobian* jacobian) {
    check(q);
    KDL::Frame frame = KDL::Frame::Identity();
    for (unsigned int i = 0, j = 0; i < d_.chain.getNrOfSegments(); ++i) {
      const KDL::Segment& segment = d_.chain.getSegment(i);
      if (segment.getJoint().getType() == KDL::Joint::None) {
        frame = frame * segment.pose(0.0);
        continue;
      }
      const KDL::Frame end = frame * segment.pose(q[j]);
      unit_twists_[j] = frame.M * segment.twist(q[j], 1.0);
      twist_points_[j] = end.p;
      frame = end;
      ++j;
    }
    const KDL::Vector tcp = frame * d_.tip_to_tcp.p;
    if (jacobian) {
      jacobian->resize(6, dof());
      for (int j = 0; j < dof(); ++j) {
        const KDL::Twist t = unit_twists_[j].RefPoint(tcp - twist_points_[j]);
        jacobian->col(j) << d_.base_rotation * vec3(t.vel), d_.base_rotation * vec3(t.rot);
      }
    }
    return eigen(d_.world_to_base * frame * d_.tip_to_tcp);
  }

  void mass(const Eigen::Ref<const Eigen::VectorXd>& q, JointMatrix& out) {
    load(q_, q);
    dyn_.JntToMass(q_, mass_);
    out = mass_.data;
  }

  // Inverse dynamics at zero acceleration: C(q, qd) qd + g(q).
  void bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
            JointVector& out) {
    load(q_, q);
    load(qd_, qd);
    rne_.CartToJnt(q_, qd_, zero_, no_wrenches_, out_);
    out = out_.data;
  }

  void gravity(const Eigen::Ref<const Eigen::VectorXd>& q, JointVector& out) {
    load(q_, q);
    dyn_.JntToGravity(q_, out_);
    out = out_.data;
  }

  void coriolis(const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& qd, JointVector& out) {
    load(q_, q);
    load(qd_, qd);
    dyn_.JntToCoriolis(q_, qd_, out_);
    out = out_.data;
  }

 private:
  static Eigen::Vector3d vec3(const KDL::Vector& v) { return {v.x(), v.y(), v.z()}; }
  void load(KDL::JntArray& a, const Eigen::Ref<const Eigen::VectorXd>& v) const {
    check(v);
    a.data = v;
  }

  const Description& d_;
  KDL::ChainDynParam dyn_;      // M(q); C qd and g(q) apart for the queries
  KDL::ChainIdSolver_RNE rne_;  // C qd + g in one pass
  KDL::JntArray q_, qd_, zero_, out_;
  KDL::JntSpaceInertiaMatrix mass_;
  KDL::Wrenches no_wrenches_;
  std::vector<KDL::Twist> unit_twists_;    // per moving joint, base frame
  std::vector<KDL::Vector> twist_points_;  // where each was taken
};

// d(J)/dt qd from the Jacobian's own columns, O(n): with column i = (v_i, w_i) at the TCP,
// d(col i)/dq_j is (w_j x v_i, w_j x w_i) for j < i, (w_i x v_i, 0) for j = i and
// (-v_j x w_i, 0) for j > i (KDL's hybrid partial derivatives, summed with prefix sums).
Vector6 bias_acceleration(const TaskJacobian& J, const Eigen::Ref<const Eigen::VectorXd>& qd) {
  Eigen::Vector3d w_before = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_after = J.topRows<3>() * qd;
  Vector6 out = Vector6::Zero();
  for (Eigen::Index i = 0; i < J.cols(); ++i) {
    const Eigen::Vector3d v = J.col(i).head<3>(), w = J.col(i).tail<3>();
    v_after -= qd[i] * v;
    out.tail<3>() += qd[i] * w_before.cross(w);
    w_before += qd[i] * w;
    out.head<3>() += qd[i] * (w_before.cross(v) - v_after.cross(w));
  }
  return out;
}

}  // namespace

struct RobotModel::Impl {
  Description d;
  // The queries of every copy share one workspace; the lock makes copies usable from any
  // thread. The 1 kHz path never takes it (it has its own Evaluator).
  std::mutex mutex;
  std::unique_ptr<Workspace> shared;
  std::unique_ptr<KDL::ChainFdSolver_RNE> fd;
  KDL::JntArray fd_q, fd_qd, fd_tau, fd_qdd;
  KDL::Wrenches fd_wrenches;
};

struct RobotModel::Evaluator::Impl {
  std::shared_ptr<const RobotModel::Impl> model;  // keeps the chain alive
  Workspace workspace;
  explicit Impl(std::shared_ptr<const RobotModel::Impl> m)
      : model(std::move(m)), workspace(model->d) {}
};

RobotModel RobotModel::from_urdf_file(const std::string& path, const ChainSpec& spec) {
  return from_urdf(read_text_file(path), spec, UrdfOrigin::of_file(path));
}

RobotModel RobotModel::from_urdf(const std::string& xml, const ChainSpec& spec,
                                 const std::string& source) {
  UrdfOrigin origin;
  origin.source = source;
  return from_urdf(xml, spec, origin);
}

namespace {

// What is wrong with the chain or the spec, in the validator's form: "file:line: what".
[[noreturn]] void fail(const UrdfIndex& index, int line, const std::string& what) {
  throw InputError(index.message(line, what));
}

// The links from `base` down to `tip`, base first.
std::vector<urdf::LinkConstSharedPtr> chain_links(const urdf::ModelInterface& model,
                                                  const ChainSpec& spec, const UrdfIndex& index) {
  if (spec.tip_link.empty()) fail(index, 0, "no tip link given for the arm chain");
  const urdf::LinkConstSharedPtr tip = model.getLink(spec.tip_link);
  if (!tip) fail(index, 0, "tip link '" + spec.tip_link + "' is not in the URDF");
  const std::string base = spec.base_link.empty() ? model.getRoot()->name : spec.base_link;
  if (!model.getLink(base)) fail(index, 0, "base link '" + base + "' is not in the URDF");
  std::vector<urdf::LinkConstSharedPtr> links;
  for (urdf::LinkConstSharedPtr l = tip; l; l = l->getParent()) {
    links.push_back(l);
    if (l->name == base) break;
  }
  if (links.back()->name != base)
    fail(index, index.link_line(spec.tip_link),
         "link '" + spec.tip_link + "' is not below base link '" + base + "'");
  std::reverse(links.begin(), links.end());
  return links;
}

// The limits a controlled joint needs; the validator has checked what URDF itself requires.
JointLimits controlled_limits(const urdf::Joint& j, const UrdfIndex& index) {
  const int line = index.joint_line(j.name);
  const std::string owner = "joint '" + j.name + "' of the arm chain";
  if (!j.limits)
    fail(index, line, owner + " has no <limit>: the tracker needs its effort and velocity");
  JointLimits lim;
  lim.velocity = j.limits->velocity;
  lim.effort = j.limits->effort;
  if (!(lim.velocity > 0.0) || !(lim.effort > 0.0))
    fail(index, line, owner + " needs velocity and effort limits > 0");
  if (j.type == urdf::Joint::CONTINUOUS) {
    lim.lower = -1e9;
    lim.upper = 1e9;
    return lim;
  }
  lim.lower = j.limits->lower;
  lim.upper = j.limits->upper;
  if (!(lim.lower < lim.upper))
    fail(index, line, owner + ": limit lower must be below upper to be controlled");
  return lim;
}

}  // namespace

RobotModel RobotModel::from_urdf(const std::string& xml, const ChainSpec& spec,
                                 const UrdfOrigin& origin) {
  const UrdfIndex index = validate_urdf(xml, origin);
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) throw InputError(index.message(0, "urdfdom rejected the description (see its log)"));
  const std::vector<urdf::LinkConstSharedPtr> links = chain_links(*model, spec, index);

  auto impl = std::make_shared<Impl>();
  Description& d = impl->d;
  d.spec = spec;
  for (std::size_t i = 1; i < links.size(); ++i) {
    const urdf::Link& link = *links[i];
    const urdf::Joint& j = *link.parent_joint;
    const KDL::Frame origin_frame = kdl(j.parent_to_joint_origin_transform);
    KDL::Joint joint(j.name, KDL::Joint::None);
    if (j.type != urdf::Joint::FIXED) {
      // The validator admits revolute, continuous, prismatic and fixed joints only.
      joint = KDL::Joint(
          j.name, origin_frame.p, origin_frame.M * kdl(j.axis),
          j.type == urdf::Joint::PRISMATIC ? KDL::Joint::TransAxis : KDL::Joint::RotAxis);
      d.names.push_back(j.name);
      d.limits.push_back(controlled_limits(j, index));
    }
    d.chain.addSegment(KDL::Segment(link.name, joint, origin_frame, inertia(link)));
  }
  if (d.names.empty()) fail(index, 0, "the chain to '" + spec.tip_link + "' has no moving joint");
  if (d.names.size() > static_cast<std::size_t>(kMaxJoints))
    fail(index, 0,
         "the chain to '" + spec.tip_link + "' has " + std::to_string(d.names.size()) +
             " moving joints; the tracker controls at most " + std::to_string(kMaxJoints));

  d.world_to_base = kdl(spec.world_to_base);
  d.tip_to_tcp = kdl(spec.tip_to_tcp);
  d.base_rotation = spec.world_to_base.linear();
  const Eigen::Vector3d g = spec.world_to_base.linear().transpose() * spec.gravity;
  d.gravity = KDL::Vector(g.x(), g.y(), g.z());
  impl->shared = std::make_unique<Workspace>(d);
  const unsigned int n = d.chain.getNrOfJoints();
  impl->fd = std::make_unique<KDL::ChainFdSolver_RNE>(d.chain, d.gravity);
  impl->fd_q.resize(n);
  impl->fd_qd.resize(n);
  impl->fd_tau.resize(n);
  impl->fd_qdd.resize(n);
  impl->fd_wrenches.assign(d.chain.getNrOfSegments(), KDL::Wrench::Zero());
  RobotModel m;
  m.impl_ = std::move(impl);
  return m;
}

int RobotModel::dof() const { return static_cast<int>(impl_->d.chain.getNrOfJoints()); }
const std::vector<std::string>& RobotModel::joint_names() const { return impl_->d.names; }
const std::vector<JointLimits>& RobotModel::limits() const { return impl_->d.limits; }
const ChainSpec& RobotModel::spec() const { return impl_->d.spec; }

Eigen::Isometry3d RobotModel::forward(const Eigen::VectorXd& q) const {
  std::lock_guard lock(impl_->mutex);
  return impl_->shared->kinematics(q, nullptr);
}

Eigen::Matrix<double, 6, Eigen::Dynamic> RobotModel::jacobian(const Eigen::VectorXd& q) const {
  std::lock_guard lock(impl_->mutex);
  TaskJacobian J;
  impl_->shared->kinematics(q, &J);
  return J;
}

Eigen::Matrix<double, 6, 1> RobotModel::jacobian_dot_qdot(const Eigen::VectorXd& q,
                                                          const Eigen::VectorXd& qd) const {
  std::lock_guard lock(impl_->mutex);
  impl_->shared->check(qd);
  TaskJacobian J;
  impl_->shared->kinematics(q, &J);
  return bias_acceleration(J, qd);
}

Eigen::MatrixXd RobotModel::mass_matrix(const Eigen::VectorXd& q) const {
  std::lock_guard lock(impl_->mutex);
  JointMatrix M;
  impl_->shared->mass(q, M);
  return M;
}

Eigen::VectorXd RobotModel::coriolis(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const {
  std::lock_guard lock(impl_->mutex);
  JointVector c;
  impl_->shared->coriolis(q, qd, c);
  return c;
}

Eigen::VectorXd RobotModel::gravity(const Eigen::VectorXd& q) const {
  std::lock_guard lock(impl_->mutex);
  JointVector g;
  impl_->shared->gravity(q, g);
  return g;
}

Eigen::VectorXd RobotModel::forward_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                             const Eigen::VectorXd& tau) const {
  std::lock_guard lock(impl_->mutex);
  Impl& m = *impl_;
  m.shared->check(q);
  m.shared->check(qd);
  m.shared->check(tau);
  m.fd_q.data = q;
  m.fd_qd.data = qd;
  m.fd_tau.data = tau;
  m.fd->CartToJnt(m.fd_q, m.fd_qd, m.fd_tau, m.fd_wrenches, m.fd_qdd);
  return m.fd_qdd.data;
}

// ---- Evaluator -------------------------------------------------------------------------------

RobotModel::Evaluator::Evaluator(const RobotModel& model)
    : impl_(std::make_unique<Impl>(model.impl_)) {}
RobotModel::Evaluator::~Evaluator() = default;
RobotModel::Evaluator::Evaluator(Evaluator&&) noexcept = default;
RobotModel::Evaluator& RobotModel::Evaluator::operator=(Evaluator&&) noexcept = default;

void RobotModel::Evaluator::evaluate(const Eigen::Ref<const Eigen::VectorXd>& q,
                                     const Eigen::Ref<const Eigen::VectorXd>& qd,
                                     ArmDynamics& out) {
  Workspace& w = impl_->workspace;
  w.check(qd);
  out.tcp = w.kinematics(q, &out.jacobian);
  out.jdot_qdot = bias_acceleration(out.jacobian, qd);
  w.mass(q, out.mass);
  w.bias(q, qd, out.bias);
}

void RobotModel::Evaluator::gravity(const Eigen::Ref<const Eigen::VectorXd>& q, JointVector& out) {
  impl_->workspace.gravity(q, out);
}

}  // namespace narrate::tracker
