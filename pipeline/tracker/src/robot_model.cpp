#include "narrate/tracker/robot_model.hpp"

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacdotsolver.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <console_bridge/console.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>

#include "narrate/core/error.hpp"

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

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw InputError(source + ": " + what);
}

// urdfdom reports why a URDF is invalid through console_bridge's (process-wide) output
// handler; collect those messages while parsing so the error can name the element.
class CollectErrors : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN)
      messages += (messages.empty() ? "" : "; ") + text;
  }
  std::string messages;
};

urdf::ModelInterfaceSharedPtr parse(const std::string& xml, std::string& errors) {
  static std::mutex mutex;
  std::lock_guard lock(mutex);
  CollectErrors collect;
  console_bridge::useOutputHandler(&collect);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (...) {
    model.reset();
  }
  console_bridge::restorePreviousOutputHandler();
  errors = collect.messages;
  return model;
}

// The link's inertia in KDL form, after checking it is physical.
KDL::RigidBodyInertia inertia(const urdf::Link& link, const std::string& source) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& in = *link.inertial;
  const std::string where = "link '" + link.name + "' inertial";
  if (!(std::isfinite(in.mass) && in.mass >= 0.0))
    fail(source, where + ": mass must be >= 0, found " + std::to_string(in.mass));
  Eigen::Matrix3d i;
  i << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (!i.allFinite()) fail(source, where + ": inertia is not finite");
  if (in.mass > 0.0) {
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(i).eigenvalues();
    if (ev.minCoeff() < -1e-12)
      fail(source, where + ": inertia tensor is not positive semi-definite");
  }
  // URDF gives the tensor about the centre of mass in the inertial frame; KDL wants it about
  // the centre of mass in the link frame.
  const Eigen::Quaterniond q(in.origin.rotation.w, in.origin.rotation.x, in.origin.rotation.y,
                             in.origin.rotation.z);
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  const Eigen::Matrix3d ic = r * i * r.transpose();
  return KDL::RigidBodyInertia(in.mass, kdl(in.origin.position),
                               KDL::RotationalInertia(ic(0, 0), ic(1, 1), ic(2, 2), ic(0, 1),
                                                      ic(0, 2), ic(1, 2)));
}

}  // namespace

struct RobotModel::Impl {
  ChainSpec spec;
  KDL::Chain chain;
  std::vector<std::string> names;
  std::vector<JointLimits> limits;
  KDL::Frame world_to_base, tip_to_tcp;
  // Solvers keep internal buffers: one set per model, guarded for safe sharing of copies.
  std::mutex mutex;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac;
  std::unique_ptr<KDL::ChainJntToJacDotSolver> jacdot;
  std::unique_ptr<KDL::ChainDynParam> dyn;
  std::unique_ptr<KDL::ChainFdSolver_RNE> fd;

  KDL::JntArray arr(const Eigen::VectorXd& v) const {
    if (v.size() != static_cast<Eigen::Index>(chain.getNrOfJoints()))
      throw std::invalid_argument("RobotModel: expected " + std::to_string(chain.getNrOfJoints()) +
                                  " joint values, got " + std::to_string(v.size()));
    KDL::JntArray a(chain.getNrOfJoints());
    a.data = v;
    return a;
  }
};

RobotModel RobotModel::from_urdf_file(const std::string& path, const ChainSpec& spec) {
  return from_urdf(read_text_file(path), spec, path);
}

RobotModel RobotModel::from_urdf(const std::string& xml, const ChainSpec& spec,
                                 const std::string& source) {
  std::string errors;
  const urdf::ModelInterfaceSharedPtr model = parse(xml, errors);
  if (!model) fail(source, "not a valid URDF: " + (errors.empty() ? "parse error" : errors));
  if (spec.tip_link.empty()) fail(source, "no tip link given for the arm chain");
  const urdf::LinkConstSharedPtr tip = model->getLink(spec.tip_link);
  if (!tip) fail(source, "tip link '" + spec.tip_link + "' is not in the URDF");
  const std::string base_name = spec.base_link.empty() ? model->getRoot()->name : spec.base_link;
  if (!model->getLink(base_name)) fail(source, "base link '" + base_name + "' is not in the URDF");

  // Every link must be physical and every mesh it names must exist, chain or not: the
  // simulator loads the whole model.
  for (const auto& [name, link] : model->links_) {
    inertia(*link, source);
    auto check = [&](const urdf::GeometrySharedPtr& g, const char* what) {
      if (!g || g->type != urdf::Geometry::MESH) return;
      const auto* mesh = static_cast<const urdf::Mesh*>(g.get());
      std::string file = mesh->filename;
      if (file.rfind("file://", 0) == 0) file = file.substr(7);
      if (file.rfind("package://", 0) == 0 || !std::filesystem::exists(file))
        fail(source, "link '" + name + "' " + what + " mesh '" + mesh->filename +
                         "' cannot be found");
    };
    if (link->visual) check(link->visual->geometry, "visual");
    if (link->collision) check(link->collision->geometry, "collision");
  }

  // Walk from the tip to the base, then build the chain base -> tip.
  std::vector<urdf::LinkConstSharedPtr> links;
  for (urdf::LinkConstSharedPtr l = tip; l; l = l->getParent()) {
    links.push_back(l);
    if (l->name == base_name) break;
  }
  if (links.back()->name != base_name)
    fail(source, "link '" + spec.tip_link + "' is not below base link '" + base_name + "'");
  std::reverse(links.begin(), links.end());

  auto impl = std::make_shared<Impl>();
  impl->spec = spec;
  for (std::size_t i = 1; i < links.size(); ++i) {
    const urdf::Link& link = *links[i];
    const urdf::JointSharedPtr& j = link.parent_joint;
    if (!j) fail(source, "link '" + link.name + "' has no parent joint");
    const KDL::Frame origin = kdl(j->parent_to_joint_origin_transform);
    KDL::Joint joint(j->name, KDL::Joint::None);
    switch (j->type) {
      case urdf::Joint::FIXED:
        break;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC: {
        const KDL::Vector axis = origin.M * kdl(j->axis);
        if (axis.Norm() < 1e-9) fail(source, "joint '" + j->name + "' has a zero axis");
        joint = KDL::Joint(j->name, origin.p, axis,
                           j->type == urdf::Joint::PRISMATIC ? KDL::Joint::TransAxis
                                                             : KDL::Joint::RotAxis);
        JointLimits lim;
        if (j->type != urdf::Joint::CONTINUOUS) {
          if (!j->limits) fail(source, "joint '" + j->name + "' has no <limit>");
          lim.lower = j->limits->lower;
          lim.upper = j->limits->upper;
          if (!(lim.lower < lim.upper))
            fail(source, "joint '" + j->name + "' limit lower >= upper");
        } else {
          lim.lower = -1e9;
          lim.upper = 1e9;
        }
        if (j->limits) {
          lim.velocity = j->limits->velocity;
          lim.effort = j->limits->effort;
        }
        if (!(lim.velocity > 0.0) || !(lim.effort > 0.0))
          fail(source, "joint '" + j->name + "' needs velocity and effort limits > 0");
        impl->names.push_back(j->name);
        impl->limits.push_back(lim);
        break;
      }
      default:
        fail(source, "joint '" + j->name + "' is of a type a serial arm chain cannot use");
    }
    impl->chain.addSegment(KDL::Segment(link.name, joint, origin, inertia(link, source)));
  }
  if (impl->names.empty()) fail(source, "the chain to '" + spec.tip_link + "' has no moving joint");

  impl->world_to_base = kdl(spec.world_to_base);
  impl->tip_to_tcp = kdl(spec.tip_to_tcp);
  const Eigen::Vector3d g = spec.world_to_base.linear().transpose() * spec.gravity;
  const KDL::Vector grav(g.x(), g.y(), g.z());
  impl->fk = std::make_unique<KDL::ChainFkSolverPos_recursive>(impl->chain);
  impl->jac = std::make_unique<KDL::ChainJntToJacSolver>(impl->chain);
  impl->jacdot = std::make_unique<KDL::ChainJntToJacDotSolver>(impl->chain);
  impl->jacdot->setRepresentation(KDL::ChainJntToJacDotSolver::HYBRID);
  impl->dyn = std::make_unique<KDL::ChainDynParam>(impl->chain, grav);
  impl->fd = std::make_unique<KDL::ChainFdSolver_RNE>(impl->chain, grav);
  RobotModel m;
  m.impl_ = std::move(impl);
  return m;
}

int RobotModel::dof() const { return static_cast<int>(impl_->chain.getNrOfJoints()); }
const std::vector<std::string>& RobotModel::joint_names() const { return impl_->names; }
const std::vector<JointLimits>& RobotModel::limits() const { return impl_->limits; }
const ChainSpec& RobotModel::spec() const { return impl_->spec; }

Eigen::Isometry3d RobotModel::forward(const Eigen::VectorXd& q) const {
  std::lock_guard lock(impl_->mutex);
  KDL::Frame f;
  impl_->fk->JntToCart(impl_->arr(q), f);
  return eigen(impl_->world_to_base * f * impl_->tip_to_tcp);
}

Eigen::Matrix<double, 6, Eigen::Dynamic> RobotModel::jacobian(const Eigen::VectorXd& q) const {
  std::lock_guard lock(impl_->mutex);
  const KDL::JntArray a = impl_->arr(q);
  KDL::Jacobian j(impl_->chain.getNrOfJoints());
  impl_->jac->JntToJac(a, j);
  // KDL's reference point is the chain tip; move it to the TCP, then rotate into the world.
  KDL::Frame tip;
  impl_->fk->JntToCart(a, tip);
  j.changeRefPoint(tip.M * impl_->tip_to_tcp.p);
  j.changeBase(impl_->world_to_base.M);
  return j.data;
}

Eigen::Matrix<double, 6, 1> RobotModel::jacobian_dot_qdot(const Eigen::VectorXd& q,
                                                          const Eigen::VectorXd& qd) const {
  std::lock_guard lock(impl_->mutex);
  const KDL::JntArray a = impl_->arr(q);
  KDL::JntArrayVel qv(a, impl_->arr(qd));
  // At the TCP: J_tcp = [I, -[r]x; 0, I] J_tip with r = R p_tcp, so
  // d/dt(J_tcp) qd = Jdot_tip qd - r x (wdot) - (w x r) x w.
  KDL::Twist tip_acc;
  impl_->jacdot->JntToJacDot(qv, tip_acc);
  KDL::Frame tip;
  impl_->fk->JntToCart(a, tip);
  KDL::Jacobian j(impl_->chain.getNrOfJoints());
  impl_->jac->JntToJac(a, j);
  Eigen::Matrix<double, 6, 1> twist = j.data * qd;
  const Eigen::Vector3d w = twist.tail<3>();
  const KDL::Vector rk = tip.M * impl_->tip_to_tcp.p;
  const Eigen::Vector3d r(rk.x(), rk.y(), rk.z());
  Eigen::Matrix<double, 6, 1> out;
  for (int i = 0; i < 3; ++i) {
    out[i] = tip_acc.vel[i];
    out[3 + i] = tip_acc.rot[i];
  }
  out.head<3>() += out.tail<3>().cross(r) + w.cross(w.cross(r));
  // Into the world frame.
  Eigen::Matrix3d rb;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) rb(i, k) = impl_->world_to_base.M(i, k);
  out.head<3>() = rb * out.head<3>().eval();
  out.tail<3>() = rb * out.tail<3>().eval();
  return out;
}

Eigen::MatrixXd RobotModel::mass_matrix(const Eigen::VectorXd& q) const {
  std::lock_guard lock(impl_->mutex);
  KDL::JntSpaceInertiaMatrix h(impl_->chain.getNrOfJoints());
  impl_->dyn->JntToMass(impl_->arr(q), h);
  return h.data;
}

Eigen::VectorXd RobotModel::coriolis(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const {
  std::lock_guard lock(impl_->mutex);
  KDL::JntArray c(impl_->chain.getNrOfJoints());
  impl_->dyn->JntToCoriolis(impl_->arr(q), impl_->arr(qd), c);
  return c.data;
}

Eigen::VectorXd RobotModel::gravity(const Eigen::VectorXd& q) const {
  std::lock_guard lock(impl_->mutex);
  KDL::JntArray g(impl_->chain.getNrOfJoints());
  impl_->dyn->JntToGravity(impl_->arr(q), g);
  return g.data;
}

Eigen::VectorXd RobotModel::forward_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                             const Eigen::VectorXd& tau) const {
  std::lock_guard lock(impl_->mutex);
  KDL::JntArray qdd(impl_->chain.getNrOfJoints());
  KDL::Wrenches ext(impl_->chain.getNrOfSegments(), KDL::Wrench::Zero());
  impl_->fd->CartToJnt(impl_->arr(q), impl_->arr(qd), impl_->arr(tau), ext, qdd);
  return qdd.data;
}

}  // namespace narrate::tracker
