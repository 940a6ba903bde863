// The Bullet side of the simulator. Arms become Featherstone multibodies: links joined by fixed
// joints are merged into one rigid body (fewer bodies, same physics), each body's frame is its
// principal inertia frame at the centre of mass (what btMultiBody expects), and every URDF link
// keeps a fixed offset from its body so any link can still be asked for.

#include "narrate/sim/world.hpp"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "narrate/core/error.hpp"
#include "narrate/sim/bounds.hpp"

namespace narrate::sim {
namespace {

// Convex margins: small, because the objects are small (a 4 cm cube).
constexpr double kMargin = 0.001;
// Contacts closer than this count as touching.
constexpr double kTouching = 1e-3;
// Gripper finger motor: fraction of the position error closed per step (then speed-limited).
constexpr double kFingerGain = 0.05;
// Hold motors: fraction of the posture error closed per step.
constexpr double kHoldGain = 0.02;

btVector3 bt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
Vec3 eig(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }
btQuaternion bt(const Quat& q) { return btQuaternion(q.x(), q.y(), q.z(), q.w()); }
Quat eig(const btQuaternion& q) { return Quat(q.w(), q.x(), q.y(), q.z()); }
btTransform bt(const Iso3& t) {
  return btTransform(bt(Quat(t.linear()).normalized()), bt(Vec3(t.translation())));
}
Iso3 eig(const btTransform& t) {
  Iso3 out = Iso3::Identity();
  out.linear() = eig(t.getRotation()).normalized().toRotationMatrix();
  out.translation() = eig(t.getOrigin());
  return out;
}

// Mass, centre of mass and inertia (about the COM) of several pieces, in a common frame.
struct MassProps {
  double mass = 0.0;
  Vec3 com = Vec3::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();

  void add(double m, const Vec3& c, const Eigen::Matrix3d& I_about_c) {
    if (m <= 0.0) return;
    const double total = mass + m;
    const Vec3 new_com = (mass * com + m * c) / total;
    auto shift = [](double mm, const Vec3& d) {
      return mm * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
    };
    inertia = inertia + shift(mass, com - new_com) + I_about_c + shift(m, c - new_com);
    mass = total;
    com = new_com;
  }

  // Principal frame (rotation with det +1) and moments, floored so Bullet never sees zero.
  std::pair<Eigen::Matrix3d, Vec3> principal() const {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (inertia + inertia.transpose()));
    Eigen::Matrix3d R = es.eigenvectors();
    if (R.determinant() < 0) R.col(2) = -R.col(2);
    Vec3 moments = es.eigenvalues();
    const double floor = std::max(1e-9, 1e-6 * moments.maxCoeff());
    for (int i = 0; i < 3; ++i) moments[i] = std::max(moments[i], floor);
    return {R, moments};
  }
};

// Where a collision object came from, indexed by its user index.
struct ColliderInfo {
  BodyKind kind = BodyKind::Object;
  int body = -1;                         // robot or object index
  std::vector<std::string> child_parts;  // per compound child: URDF link or object part name
  std::vector<bool> child_finger;
};

}  // namespace

struct World::Impl {
  struct LinkFrame {
    int bullet_link = -1;            // -1: the base
    Iso3 offset = Iso3::Identity();  // URDF link frame in the bullet link frame
  };

  struct BulletLink {  // per multibody link, what gravity compensation and Jacobians need
    int parent = -1;
    bool prismatic = false;
    Vec3 axis = Vec3::UnitZ();         // in the link frame
    Vec3 pivot_to_com = Vec3::Zero();  // in the link frame
    double mass = 0.0;
    int arm_index = -1;  // position in the arm joint vector, -1 for fingers
  };

  struct Robot {
    std::string name;
    RobotSpec spec;
    Pose base;
    std::unique_ptr<btMultiBody> mb;
    std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
    std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
    std::vector<std::unique_ptr<btMultiBodyJointMotor>> hold_motors;  // per arm joint
    std::vector<std::unique_ptr<btMultiBodyJointMotor>> finger_motors;
    std::vector<LinkFrame> frames;  // per URDF link
    std::vector<BulletLink> links;
    std::vector<int> arm_links;     // bullet link per arm joint
    std::vector<int> finger_links;  // bullet link per finger joint
    std::vector<std::string> arm_joint_names;
    std::vector<std::string> finger_link_names;  // URDF child links of the finger joints
    std::vector<double> lower, upper, effort, damping;
    std::vector<double> command, applied;
    ControlMode mode = ControlMode::Torque;
    std::vector<double> hold_q;
    GripperCommand gripper;
    double finger_force = 0.0;
    double max_width = 0.0;
    int tcp_link = -1;
    int push_link = -2;  // bullet link of the external force; -2: none
    Vec3 push_force = Vec3::Zero();
  };

  struct Object {
    ObjectSpec spec;
    std::unique_ptr<btCollisionObject> fixture;  // fixed objects
    std::unique_ptr<btRigidBody> body;           // movable objects
    Iso3 object_in_body = Iso3::Identity();      // object frame in the body (COM) frame
    Iso3 fixed_pose = Iso3::Identity();
  };

  explicit Impl(const WorldOptions& o)
      : options(o), dispatcher(&config), world(&dispatcher, &broadphase, &solver, &config) {
    world.setGravity(bt(o.gravity));
    btContactSolverInfo& info = world.getSolverInfo();
    info.m_numIterations = o.solver_iterations;
    info.m_timeStep = o.time_step;
    // Determinism: fixed order, no randomisation; warm starting keeps stacks and grasps steady.
    info.m_solverMode &= ~SOLVER_RANDMIZE_ORDER;
    info.m_solverMode |= SOLVER_USE_WARMSTARTING | SOLVER_USE_2_FRICTION_DIRECTIONS;
    // Stop iterating once the impulses have settled (most steps need a few iterations).
    info.m_leastSquaresResidualThreshold = 1e-12;
    world.setSynchronizeAllMotionStates(false);
  }

  ~Impl() {
    // Constraints and bodies leave the world before they are destroyed.
    for (auto& r : robots) {
      for (auto& m : r.hold_motors) world.removeMultiBodyConstraint(m.get());
      for (auto& m : r.finger_motors) world.removeMultiBodyConstraint(m.get());
      for (auto& l : r.limits) world.removeMultiBodyConstraint(l.get());
      for (auto& c : r.colliders) world.removeCollisionObject(c.get());
      world.removeMultiBody(r.mb.get());
    }
    for (auto& o : objects) {
      if (o.body) world.removeRigidBody(o.body.get());
      if (o.fixture) world.removeCollisionObject(o.fixture.get());
    }
  }

  WorldOptions options;
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher;
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;  // owned; compounds refer to children
  std::vector<ColliderInfo> collider_info;
  std::vector<Robot> robots;
  std::vector<Object> objects;
  std::uint64_t tick = 0;
  mutable btAlignedObjectArray<btQuaternion> scratch_q;
  mutable btAlignedObjectArray<btVector3> scratch_v;

  // ---- lookup ---------------------------------------------------------------------------------
  Robot& robot(const std::string& name) {
    for (auto& r : robots)
      if (r.name == name) return r;
    throw InputError("unknown robot '" + name + "'" + robot_list());
  }
  const Robot& robot(const std::string& name) const { return const_cast<Impl*>(this)->robot(name); }
  std::string robot_list() const {
    std::string s;
    for (const auto& r : robots) s += (s.empty() ? "" : ", ") + r.name;
    return " (robots: " + (s.empty() ? std::string("none") : s) + ")";
  }
  Object& object(const std::string& name) {
    for (auto& o : objects)
      if (o.spec.name == name) return o;
    std::string s;
    for (const auto& o : objects) s += (s.empty() ? "" : ", ") + o.spec.name;
    throw InputError("unknown object '" + name + "' (objects: " + (s.empty() ? "none" : s) + ")");
  }
  const Object& object(const std::string& name) const {
    return const_cast<Impl*>(this)->object(name);
  }

  // ---- shapes ---------------------------------------------------------------------------------
  btCollisionShape* make_shape(const Shape& s) {
    std::unique_ptr<btCollisionShape> shape;
    switch (s.kind) {
      case ShapeKind::Box:
        shape = std::make_unique<btBoxShape>(bt(Vec3(s.size / 2.0)));
        break;
      case ShapeKind::Cylinder:
        shape = std::make_unique<btCylinderShapeZ>(btVector3(s.radius, s.radius, s.length / 2.0));
        break;
      case ShapeKind::Sphere:
        shape = std::make_unique<btSphereShape>(s.radius);
        break;
      case ShapeKind::Mesh: {
        auto hull = std::make_unique<btConvexHullShape>();
        for (const Vec3& v : s.mesh->vertices)
          hull->addPoint(bt(Vec3(v.cwiseProduct(s.scale))), false);
        hull->recalcLocalAabb();
        hull->optimizeConvexHull();
        shape = std::move(hull);
        break;
      }
    }
    shape->setMargin(kMargin);
    shapes.push_back(std::move(shape));
    return shapes.back().get();
  }

  btCompoundShape* make_compound() {
    auto c = std::make_unique<btCompoundShape>();
    btCompoundShape* raw = c.get();
    shapes.push_back(std::move(c));
    return raw;
  }

  // ---- robots ---------------------------------------------------------------------------------
  void add_robot(const std::string& name, const RobotSpec& spec, const Pose& base,
                 const std::vector<double>& q0);
  void build_multibody(Robot& r);
  static void check_masses(const RobotDescription& d, const RobotSpec& spec);
  void update_kinematics(const Robot& r) const { r.mb->forwardKinematics(scratch_q, scratch_v); }
  Iso3 bullet_link_world(const Robot& r, int link) const {
    if (link < 0) return eig(r.mb->getBaseWorldTransform());
    return eig(r.mb->getLink(link).m_cachedWorldTransform);
  }
  Iso3 link_world(const Robot& r, int urdf_link) const {
    const LinkFrame& f = r.frames[urdf_link];
    return bullet_link_world(r, f.bullet_link) * f.offset;
  }
  std::vector<double> gravity_torques(const Robot& r) const;
  Eigen::MatrixXd jacobian(const Robot& r, int urdf_link) const;
  void set_mode_hold(Robot& r);
  void set_mode_torque(Robot& r);
  void apply_commands(Robot& r);
  std::vector<double> joint_positions(const Robot& r) const {
    std::vector<double> q;
    for (int l : r.arm_links) q.push_back(r.mb->getJointPos(l));
    return q;
  }

  // ---- objects --------------------------------------------------------------------------------
  void add_object(const ObjectSpec& spec);
  Iso3 object_world(const Object& o) const {
    if (o.body) return eig(o.body->getWorldTransform()) * o.object_in_body;
    return o.fixed_pose;
  }

  ContactSide side(const btCollisionObject* obj, int child) const;
};

// ==== robots
// ======================================================================================

void World::Impl::add_robot(const std::string& name, const RobotSpec& spec, const Pose& base,
                            const std::vector<double>& q0) {
  for (const auto& r : robots)
    if (r.name == name) throw InputError("robot '" + name + "' is already in the world");
  if (!base.position.allFinite() || !base.orientation.coeffs().allFinite())
    throw InputError("robot '" + name + "': base pose is not finite");
  Robot r;
  r.name = name;
  r.spec = spec;
  r.base = base;
  const RobotDescription& d = spec.description;
  for (const auto& f : spec.finger_joints) {
    const int j = d.joint_index(f);
    if (j < 0 || d.joints[j].type != JointType::Prismatic)
      throw InputError("robot '" + name + "': finger joint '" + f +
                       "' is not a prismatic joint of " + d.source);
  }
  if (!spec.tcp_link.empty() && d.link_index(spec.tcp_link) < 0)
    throw InputError("robot '" + name + "': TCP link '" + spec.tcp_link + "' is not in " +
                     d.source);
  // Everything that can be wrong is checked before anything enters the Bullet world.
  std::size_t arm_joints = 0;
  for (int j : d.movable_joints())
    arm_joints += std::find(spec.finger_joints.begin(), spec.finger_joints.end(),
                            d.joints[j].name) == spec.finger_joints.end();
  if (arm_joints == 0) throw InputError(d.source + ": the robot has no movable arm joint");
  const std::vector<double>& q = q0.empty() ? spec.home : q0;
  if (q.size() != arm_joints)
    throw InputError("robot '" + name + "': " + std::to_string(q.size()) +
                     " initial joint positions given, the arm has " + std::to_string(arm_joints) +
                     " joints");
  for (double v : q)
    if (!std::isfinite(v)) throw InputError("robot '" + name + "': initial posture not finite");
  check_masses(d, spec);
  robots.push_back(std::move(r));
  build_multibody(robots.back());
  Robot& rb = robots.back();
  for (std::size_t k = 0; k < q.size(); ++k) {
    const double v = std::clamp(q[k], rb.lower[k], rb.upper[k]);
    rb.mb->setJointPos(rb.arm_links[k], v);
  }
  for (int l : rb.finger_links) rb.mb->setJointPos(l, rb.max_width / rb.finger_links.size());
  rb.gripper.width = rb.max_width;
  rb.gripper.max_force = rb.spec.max_grasp_force;
  rb.mb->updateCollisionObjectWorldTransforms(scratch_q, scratch_v);
  update_kinematics(rb);
}

// Every moving link, together with the links fixed to it, must have mass.
void World::Impl::check_masses(const RobotDescription& d, const RobotSpec&) {
  std::vector<double> mass(d.links.size(), 0.0);
  std::vector<int> head(d.links.size(), -1);
  // Joints are depth-first, so a parent's head is known before its children's.
  head[d.root_link] = d.root_link;
  for (const Joint& j : d.joints)
    head[j.child_link] = j.movable() ? j.child_link : head[j.parent_link];
  for (std::size_t l = 0; l < d.links.size(); ++l)
    if (d.links[l].inertial && head[l] >= 0) mass[head[l]] += d.links[l].inertial->mass;
  for (const Joint& j : d.joints)
    if (j.movable() && mass[j.child_link] <= 0.0)
      throw InputError(d.source + ": link '" + d.links[j.child_link].name +
                       "' is moved by joint '" + j.name +
                       "' but has no mass (give it or a link fixed to it an <inertial>)");
}

void World::Impl::build_multibody(Robot& r) {
  const RobotDescription& d = r.spec.description;
  std::set<int> finger_joints;
  for (const auto& f : r.spec.finger_joints) finger_joints.insert(d.joint_index(f));

  // Bodies: the root, and every link whose parent joint moves. Members: links merged into them.
  std::vector<int> body_of(d.links.size(), -1);
  std::vector<Iso3> in_head(d.links.size(), Iso3::Identity());  // link frame in its head frame
  std::vector<int> heads;
  std::vector<int> order;  // links, parents before children
  std::vector<int> stack{d.root_link};
  while (!stack.empty()) {
    const int l = stack.back();
    stack.pop_back();
    order.push_back(l);
    const auto& kids = d.links[l].child_joints;
    for (auto it = kids.rbegin(); it != kids.rend(); ++it)
      stack.push_back(d.joints[*it].child_link);
  }
  for (int l : order) {
    const int pj = d.links[l].parent_joint;
    if (pj < 0 || d.joints[pj].movable()) {
      body_of[l] = static_cast<int>(heads.size());
      heads.push_back(l);
    } else {
      const int parent = d.joints[pj].parent_link;
      body_of[l] = body_of[parent];
      in_head[l] = in_head[parent] * d.joints[pj].origin.isometry();
    }
  }

  // Mass properties per body, in its head frame; the bullet frame is the principal frame.
  const std::size_t nbodies = heads.size();
  std::vector<MassProps> props(nbodies);
  for (int l : order) {
    if (!d.links[l].inertial) continue;
    const Inertial& in = *d.links[l].inertial;
    const Eigen::Matrix3d R = in_head[l].linear();
    props[body_of[l]].add(in.mass, in_head[l] * in.com, R * in.inertia * R.transpose());
  }
  std::vector<Iso3> bullet_in_head(nbodies, Iso3::Identity());
  std::vector<Vec3> moments(nbodies, Vec3::Zero());
  for (std::size_t b = 0; b < nbodies; ++b) {
    if (props[b].mass > 0.0) {
      const auto [R, m] = props[b].principal();
      bullet_in_head[b].linear() = R;
      bullet_in_head[b].translation() = props[b].com;
      moments[b] = m;
    }
  }

  r.frames.resize(d.links.size());
  for (std::size_t l = 0; l < d.links.size(); ++l) {
    const int b = body_of[l];
    r.frames[l].bullet_link = b - 1;  // body 0 is the base
    r.frames[l].offset = bullet_in_head[b].inverse() * in_head[l];
  }

  const int nlinks = static_cast<int>(nbodies) - 1;
  r.mb = std::make_unique<btMultiBody>(nlinks, std::max(props[0].mass, 0.0), bt(moments[0]),
                                       /*fixedBase=*/true, /*canSleep=*/false);
  r.links.resize(nlinks);
  for (int b = 1; b <= nlinks; ++b) {
    const int head = heads[b];
    const Joint& j = d.joints[d.links[head].parent_joint];
    const int parent_body = body_of[j.parent_link];
    // Joint frame (= head frame at q = 0) in the parent's bullet frame.
    const Iso3 joint_in_parent = r.frames[j.parent_link].offset * j.origin.isometry();
    const Iso3& C = bullet_in_head[b];
    const Eigen::Matrix3d R_pc = joint_in_parent.linear() * C.linear();
    const btQuaternion rot_parent_to_this = bt(Quat(R_pc.transpose()).normalized());
    const Vec3 axis = C.linear().transpose() * j.axis;
    const Vec3 parent_com_to_pivot = joint_in_parent.translation();
    const Vec3 pivot_to_com = C.linear().transpose() * C.translation();
    const int i = b - 1;
    if (j.type == JointType::Prismatic) {
      r.mb->setupPrismatic(i, props[b].mass, bt(moments[b]), parent_body - 1, rot_parent_to_this,
                           bt(axis), bt(parent_com_to_pivot), bt(pivot_to_com), true);
    } else {
      r.mb->setupRevolute(i, props[b].mass, bt(moments[b]), parent_body - 1, rot_parent_to_this,
                          bt(axis), bt(parent_com_to_pivot), bt(pivot_to_com), true);
    }
    BulletLink& bl = r.links[i];
    bl.parent = parent_body - 1;
    bl.prismatic = j.type == JointType::Prismatic;
    bl.axis = axis;
    bl.pivot_to_com = pivot_to_com;
    bl.mass = props[b].mass;
  }
  r.mb->finalizeMultiDof();
  r.mb->setBaseWorldTransform(bt(r.base.isometry() * bullet_in_head[0]));
  r.mb->setHasSelfCollision(false);
  r.mb->setLinearDamping(0.0);
  r.mb->setAngularDamping(0.0);
  r.mb->setUseGyroTerm(true);
  r.mb->setMaxCoordinateVelocity(100.0);
  world.addMultiBody(r.mb.get());

  // Arm joints and fingers in depth-first order.
  for (int j : d.movable_joints()) {
    const Joint& joint = d.joints[j];
    const int link = body_of[joint.child_link] - 1;
    const double lo = joint.limits.bounded ? joint.limits.lower : -1e9;
    const double hi = joint.limits.bounded ? joint.limits.upper : 1e9;
    if (finger_joints.count(j)) {
      r.finger_links.push_back(link);
      r.finger_link_names.push_back(d.links[joint.child_link].name);
      r.max_width += joint.limits.upper;
    } else {
      r.links[link].arm_index = static_cast<int>(r.arm_links.size());
      r.arm_links.push_back(link);
      r.arm_joint_names.push_back(joint.name);
      r.lower.push_back(lo);
      r.upper.push_back(hi);
      r.effort.push_back(joint.limits.effort > 0.0 ? joint.limits.effort : 1e9);
      r.damping.push_back(joint.damping);
    }
    if (joint.limits.bounded) {
      r.limits.push_back(
          std::make_unique<btMultiBodyJointLimitConstraint>(r.mb.get(), link, lo, hi));
      world.addMultiBodyConstraint(r.limits.back().get());
    }
  }
  r.command.assign(r.arm_links.size(), 0.0);
  r.applied.assign(r.arm_links.size(), 0.0);
  for (int l : r.arm_links) {
    r.hold_motors.push_back(std::make_unique<btMultiBodyJointMotor>(r.mb.get(), l, 0.0, 0.0));
  }
  for (int l : r.finger_links) {
    r.finger_motors.push_back(std::make_unique<btMultiBodyJointMotor>(r.mb.get(), l, 0.0, 0.0));
    world.addMultiBodyConstraint(r.finger_motors.back().get());
  }
  r.tcp_link =
      r.spec.tcp_link.empty() ? static_cast<int>(order.back()) : d.link_index(r.spec.tcp_link);

  // Colliders: one compound per body holding its members' collision shapes.
  std::set<int> finger_link_set;
  for (int j : finger_joints) {
    // The finger's child link and everything fixed to it.
    for (int l : order)
      if (body_of[l] == body_of[d.joints[j].child_link]) finger_link_set.insert(l);
  }
  const int robot_index = static_cast<int>(robots.size()) - 1;
  for (std::size_t b = 0; b < nbodies; ++b) {
    btCompoundShape* compound = nullptr;
    ColliderInfo info;
    info.kind = BodyKind::Robot;
    info.body = robot_index;
    for (int l : order) {
      if (body_of[l] != static_cast<int>(b)) continue;
      for (const LinkShape& s : d.links[l].collisions) {
        if (!compound) compound = make_compound();
        const Iso3 t = r.frames[l].offset * s.origin.isometry();
        compound->addChildShape(bt(t), make_shape(s.shape));
        info.child_parts.push_back(d.links[l].name);
        info.child_finger.push_back(finger_link_set.count(l) > 0);
      }
    }
    if (!compound) continue;
    const int link = static_cast<int>(b) - 1;
    auto col = std::make_unique<btMultiBodyLinkCollider>(r.mb.get(), link);
    col->setCollisionShape(compound);
    const bool finger = !info.child_finger.empty() && info.child_finger[0];
    col->setFriction(finger ? options.finger_friction : options.link_friction);
    col->setRollingFriction(0.0);
    col->setSpinningFriction(finger ? options.finger_spinning_friction : 0.0);
    col->setRestitution(0.0);
    col->setCollisionFlags(col->getCollisionFlags() | btCollisionObject::CF_HAS_FRICTION_ANCHOR);
    col->setUserIndex(static_cast<int>(collider_info.size()));
    collider_info.push_back(std::move(info));
    if (link < 0) {
      // The base is bolted to the table: static, so it never tests against fixtures.
      col->setCollisionFlags(col->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
      world.addCollisionObject(col.get(), btBroadphaseProxy::StaticFilter,
                               btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
      r.mb->setBaseCollider(col.get());
    } else {
      world.addCollisionObject(col.get(), btBroadphaseProxy::DefaultFilter,
                               btBroadphaseProxy::AllFilter);
      r.mb->getLink(link).m_collider = col.get();
    }
    col->setActivationState(DISABLE_DEACTIVATION);
    r.colliders.push_back(std::move(col));
  }
}

std::vector<double> World::Impl::gravity_torques(const Robot& r) const {
  const int n = static_cast<int>(r.links.size());
  std::vector<double> tau(r.arm_links.size(), 0.0);
  const Vec3 g = options.gravity;
  std::vector<Vec3> com(n);
  std::vector<Iso3> tf(n);
  for (int i = 0; i < n; ++i) {
    tf[i] = bullet_link_world(r, i);
    com[i] = tf[i].translation();
  }
  for (int i = 0; i < n; ++i) {
    const int k = r.links[i].arm_index;
    if (k < 0) continue;
    const Vec3 axis = tf[i].linear() * r.links[i].axis;
    const Vec3 pivot = com[i] - tf[i].linear() * r.links[i].pivot_to_com;
    double q = 0.0;
    for (int j = i; j < n; ++j) {
      // Is j in the subtree of i?
      int a = j;
      while (a > i) a = r.links[a].parent;
      if (a != i) continue;
      const Vec3 f = r.links[j].mass * g;
      q += r.links[i].prismatic ? f.dot(axis) : f.dot(axis.cross(com[j] - pivot));
    }
    tau[k] = -q;
  }
  return tau;
}

Eigen::MatrixXd World::Impl::jacobian(const Robot& r, int urdf_link) const {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, static_cast<Eigen::Index>(r.arm_links.size()));
  const Vec3 p = link_world(r, urdf_link).translation();
  for (int i = r.frames[urdf_link].bullet_link; i >= 0; i = r.links[i].parent) {
    const int k = r.links[i].arm_index;
    if (k < 0) continue;
    const Iso3 tf = bullet_link_world(r, i);
    const Vec3 axis = tf.linear() * r.links[i].axis;
    const Vec3 pivot = tf.translation() - tf.linear() * r.links[i].pivot_to_com;
    if (r.links[i].prismatic) {
      J.block<3, 1>(0, k) = axis;
    } else {
      J.block<3, 1>(0, k) = axis.cross(p - pivot);
      J.block<3, 1>(3, k) = axis;
    }
  }
  return J;
}

void World::Impl::set_mode_hold(Robot& r) {
  if (r.mode == ControlMode::Hold) return;
  r.mode = ControlMode::Hold;
  r.hold_q = joint_positions(r);
  for (auto& m : r.hold_motors) world.addMultiBodyConstraint(m.get());
}

void World::Impl::set_mode_torque(Robot& r) {
  if (r.mode == ControlMode::Torque) return;
  r.mode = ControlMode::Torque;
  for (auto& m : r.hold_motors) world.removeMultiBodyConstraint(m.get());
}

void World::Impl::apply_commands(Robot& r) {
  const double dt = options.time_step;
  if (r.mode == ControlMode::Torque) {
    for (std::size_t k = 0; k < r.arm_links.size(); ++k) {
      const int l = r.arm_links[k];
      const double tau = r.command[k] - r.damping[k] * r.mb->getJointVel(l);
      r.applied[k] = tau;
      r.mb->addJointTorque(l, tau);
    }
  } else {
    const std::vector<double> g = gravity_torques(r);
    for (std::size_t k = 0; k < r.arm_links.size(); ++k) {
      const int l = r.arm_links[k];
      r.mb->addJointTorque(l, g[k]);
      r.applied[k] = g[k];
      btMultiBodyJointMotor& m = *r.hold_motors[k];
      m.setPositionTarget(r.hold_q[k], kHoldGain);
      m.setVelocityTarget(0.0, 1.0);
      m.setMaxAppliedImpulse(std::max(0.0, r.effort[k] - std::abs(g[k])) * dt);
    }
  }
  if (r.push_link >= 0)
    r.mb->addLinkForce(r.push_link, bt(r.push_force));
  else if (r.push_link == -1)
    r.mb->addBaseForce(bt(r.push_force));
  const double per_finger = r.finger_links.empty() ? 0.0
                                                   : std::clamp(r.gripper.width, 0.0, r.max_width) /
                                                         r.finger_links.size();
  for (auto& m : r.finger_motors) {
    m->setPositionTarget(per_finger, kFingerGain);
    m->setVelocityTarget(0.0, 1.0);
    m->setRhsClamp(r.spec.finger_speed);
    m->setMaxAppliedImpulse(r.gripper.max_force * dt);
  }
}

// ==== objects
// =====================================================================================

void World::Impl::add_object(const ObjectSpec& spec) {
  for (const auto& o : objects)
    if (o.spec.name == spec.name)
      throw InputError("object '" + spec.name + "' is already in the world");
  for (const auto& r : robots)
    if (r.name == spec.name) throw InputError("object '" + spec.name + "' has a robot's name");
  if (spec.name.empty()) throw InputError("an object needs a name");
  if (!std::isfinite(spec.mass)) throw InputError("object '" + spec.name + "': mass is not finite");
  if (!spec.pose.position.allFinite() || !spec.pose.orientation.coeffs().allFinite())
    throw InputError("object '" + spec.name + "': pose is not finite");
  Object o;
  o.spec = spec;
  o.spec.pose.orientation.normalize();

  // Mass spread over the colliding parts by volume.
  MassProps props;
  double volume = 0.0;
  for (const auto& p : spec.parts)
    if (p.collides) volume += p.shape.volume();
  if (!spec.fixed() && volume <= 0.0)
    throw InputError("object '" + spec.name + "': a movable object needs colliding parts");
  if (!spec.fixed()) {
    for (const auto& p : spec.parts) {
      if (!p.collides) continue;
      const double m = spec.mass * p.shape.volume() / volume;
      const Eigen::Matrix3d R = p.pose.orientation.toRotationMatrix();
      const Vec3 c = p.pose.isometry() * p.shape.centroid();
      props.add(m, c, m * R * p.shape.unit_inertia() * R.transpose());
    }
  }
  Iso3 body_in_object = Iso3::Identity();
  Vec3 moments = Vec3::Zero();
  if (!spec.fixed()) {
    const auto [R, m] = props.principal();
    body_in_object.linear() = R;
    body_in_object.translation() = props.com;
    moments = m;
  }
  o.object_in_body = body_in_object.inverse();

  btCompoundShape* compound = make_compound();
  ColliderInfo info;
  info.kind = spec.fixed() ? BodyKind::Fixture : BodyKind::Object;
  info.body = static_cast<int>(objects.size());
  for (const auto& p : spec.parts) {
    if (!p.collides) continue;
    compound->addChildShape(bt(o.object_in_body * p.pose.isometry()), make_shape(p.shape));
    info.child_parts.push_back(p.name);
    info.child_finger.push_back(false);
  }
  const Iso3 world_pose = o.spec.pose.isometry();
  const int user = static_cast<int>(collider_info.size());
  collider_info.push_back(std::move(info));
  const SurfaceMaterial& mat = spec.material;
  if (spec.fixed()) {
    o.fixed_pose = world_pose;
    auto obj = std::make_unique<btCollisionObject>();
    obj->setCollisionShape(compound);
    obj->setWorldTransform(bt(world_pose));
    obj->setFriction(mat.friction);
    obj->setRollingFriction(mat.rolling_friction);
    obj->setSpinningFriction(mat.spinning_friction);
    obj->setRestitution(mat.restitution);
    obj->setUserIndex(user);
    obj->setCollisionFlags(obj->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
    world.addCollisionObject(obj.get(), btBroadphaseProxy::StaticFilter,
                             btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
    o.fixture = std::move(obj);
  } else {
    btRigidBody::btRigidBodyConstructionInfo ci(spec.mass, nullptr, compound, bt(moments));
    ci.m_startWorldTransform = bt(world_pose * body_in_object);
    ci.m_friction = mat.friction;
    ci.m_rollingFriction = mat.rolling_friction;
    ci.m_spinningFriction = mat.spinning_friction;
    ci.m_restitution = mat.restitution;
    ci.m_linearDamping = 0.0;
    ci.m_angularDamping = 0.0;
    auto body = std::make_unique<btRigidBody>(ci);
    body->setUserIndex(user);
    body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_HAS_FRICTION_ANCHOR);
    // Resting objects sleep (cheap) and wake when touched; thresholds suit small objects.
    body->setSleepingThresholds(0.005, 0.02);
    world.addRigidBody(body.get());
    o.body = std::move(body);
  }
  objects.push_back(std::move(o));
}

ContactSide World::Impl::side(const btCollisionObject* obj, int child) const {
  ContactSide s;
  const int user = obj->getUserIndex();
  if (user < 0 || user >= static_cast<int>(collider_info.size())) return s;
  const ColliderInfo& info = collider_info[user];
  s.kind = info.kind;
  s.body = info.kind == BodyKind::Robot ? robots[info.body].name : objects[info.body].spec.name;
  const std::size_t c = child >= 0 && child < static_cast<int>(info.child_parts.size()) ? child : 0;
  if (!info.child_parts.empty()) {
    s.part = info.child_parts[c];
    s.finger = info.child_finger[c];
  }
  return s;
}

// ==== World
// =======================================================================================

World::World(WorldOptions options) : impl_(std::make_unique<Impl>(options)) {
  if (!(options.time_step > 0.0) || !std::isfinite(options.time_step))
    throw InputError("time step must be > 0");
}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::add_robot(const std::string& name, const RobotSpec& spec, const Pose& base,
                      const std::vector<double>& q0) {
  impl_->add_robot(name, spec, base, q0);
}

void World::add_object(const ObjectSpec& spec) { impl_->add_object(spec); }

void World::step(int ticks) {
  Impl& w = *impl_;
  for (int t = 0; t < ticks; ++t) {
    for (auto& r : w.robots) w.apply_commands(r);
    w.world.stepSimulation(w.options.time_step, 0, w.options.time_step);
    ++w.tick;
    for (auto& r : w.robots) {
      w.update_kinematics(r);
      double f = 0.0;
      for (auto& m : r.finger_motors) f = std::max(f, std::abs(m->getAppliedImpulse(0)));
      r.finger_force = f / w.options.time_step;
      if (r.mode == ControlMode::Hold)
        for (std::size_t k = 0; k < r.hold_motors.size(); ++k)
          r.applied[k] += r.hold_motors[k]->getAppliedImpulse(0) / w.options.time_step;
    }
  }
}

double World::time() const { return static_cast<double>(impl_->tick) * impl_->options.time_step; }
std::uint64_t World::ticks() const { return impl_->tick; }
double World::time_step() const { return impl_->options.time_step; }

std::vector<std::string> World::robot_names() const {
  std::vector<std::string> out;
  for (const auto& r : impl_->robots) out.push_back(r.name);
  return out;
}

const RobotSpec& World::robot_spec(const std::string& robot) const {
  return impl_->robot(robot).spec;
}

Pose World::base_pose(const std::string& robot) const { return impl_->robot(robot).base; }

std::vector<std::string> World::arm_joint_names(const std::string& robot) const {
  return impl_->robot(robot).arm_joint_names;
}

JointState World::joint_state(const std::string& robot) const {
  const auto& r = impl_->robot(robot);
  JointState s;
  for (std::size_t k = 0; k < r.arm_links.size(); ++k) {
    s.position.push_back(r.mb->getJointPos(r.arm_links[k]));
    s.velocity.push_back(r.mb->getJointVel(r.arm_links[k]));
    s.torque.push_back(r.applied[k]);
  }
  return s;
}

CommandStatus World::set_joint_torques(const std::string& robot, std::span<const double> torques) {
  auto& r = impl_->robot(robot);
  CommandStatus status;
  if (torques.size() != r.arm_links.size()) {
    status.accepted = false;
    status.message = "robot '" + robot + "': " + std::to_string(torques.size()) +
                     " torques given, the arm has " + std::to_string(r.arm_links.size()) +
                     " joints; arm held";
  } else {
    for (std::size_t k = 0; k < torques.size(); ++k) {
      if (!std::isfinite(torques[k])) {
        status.accepted = false;
        status.message = "robot '" + robot + "': torque for " + r.arm_joint_names[k] +
                         " is not finite; arm held";
        break;
      }
    }
  }
  if (!status.accepted) {
    impl_->set_mode_hold(r);
    return status;
  }
  for (std::size_t k = 0; k < torques.size(); ++k) {
    const double v = std::clamp(torques[k], -r.effort[k], r.effort[k]);
    if (v != torques[k]) {
      status.clamped = true;
      status.message = "clamped to the torque limits";
    }
    r.command[k] = v;
  }
  impl_->set_mode_torque(r);
  return status;
}

void World::hold(const std::string& robot) { impl_->set_mode_hold(impl_->robot(robot)); }

ControlMode World::control_mode(const std::string& robot) const { return impl_->robot(robot).mode; }

std::vector<double> World::gravity_torques(const std::string& robot) const {
  return impl_->gravity_torques(impl_->robot(robot));
}

void World::set_joint_positions(const std::string& robot, const std::vector<double>& q) {
  auto& r = impl_->robot(robot);
  if (q.size() != r.arm_links.size())
    throw InputError("robot '" + robot + "': " + std::to_string(q.size()) +
                     " joint positions given, the arm has " + std::to_string(r.arm_links.size()));
  for (std::size_t k = 0; k < q.size(); ++k) {
    if (!std::isfinite(q[k])) throw InputError("robot '" + robot + "': joint position not finite");
    r.mb->setJointPos(r.arm_links[k], std::clamp(q[k], r.lower[k], r.upper[k]));
    r.mb->setJointVel(r.arm_links[k], 0.0);
  }
  for (int l : r.finger_links) r.mb->setJointVel(l, 0.0);
  r.mb->updateCollisionObjectWorldTransforms(impl_->scratch_q, impl_->scratch_v);
  impl_->update_kinematics(r);
  if (r.mode == ControlMode::Hold) r.hold_q = impl_->joint_positions(r);
}

CommandStatus World::set_gripper(const std::string& robot, const GripperCommand& command) {
  auto& r = impl_->robot(robot);
  CommandStatus status;
  if (r.finger_links.empty()) {
    status.accepted = false;
    status.message = "robot '" + robot + "' has no gripper";
    return status;
  }
  if (!std::isfinite(command.width) || !std::isfinite(command.max_force) || command.width < 0.0 ||
      command.max_force < 0.0) {
    status.accepted = false;
    status.message = "robot '" + robot + "': gripper width and force must be finite and >= 0";
    return status;
  }
  GripperCommand c = command;
  if (c.width > r.max_width || c.max_force > r.spec.max_grasp_force) {
    status.clamped = true;
    status.message = "clamped to the gripper's stroke and force";
  }
  c.width = std::min(c.width, r.max_width);
  c.max_force = std::min(c.max_force, r.spec.max_grasp_force);
  r.gripper = c;
  return status;
}

GripperState World::gripper(const std::string& robot) const {
  const auto& r = impl_->robot(robot);
  GripperState s;
  s.present = !r.finger_links.empty();
  for (int l : r.finger_links) {
    s.width += r.mb->getJointPos(l);
    s.width_velocity += r.mb->getJointVel(l);
  }
  s.command = r.gripper;
  s.force = r.finger_force;
  s.max_width = r.max_width;
  return s;
}

void World::set_external_force(const std::string& robot, const std::string& link,
                               const Vec3& force) {
  auto& r = impl_->robot(robot);
  const int l = r.spec.description.link_index(link);
  if (l < 0) throw InputError("robot '" + robot + "' has no link '" + link + "'");
  if (!force.allFinite())
    throw InputError("external force on '" + robot + "/" + link + "' is not finite");
  r.push_force = force;
  r.push_link = force.isZero() ? -2 : r.frames[l].bullet_link;
}

Pose World::link_pose(const std::string& robot, const std::string& link) const {
  const auto& r = impl_->robot(robot);
  const int l = r.spec.description.link_index(link);
  if (l < 0) throw InputError("robot '" + robot + "' has no link '" + link + "'");
  return Pose::from(impl_->link_world(r, l));
}

Pose World::tcp_pose(const std::string& robot) const {
  const auto& r = impl_->robot(robot);
  return Pose::from(impl_->link_world(r, r.tcp_link));
}

Eigen::MatrixXd World::jacobian(const std::string& robot, const std::string& link) const {
  const auto& r = impl_->robot(robot);
  const int l = r.spec.description.link_index(link);
  if (l < 0) throw InputError("robot '" + robot + "' has no link '" + link + "'");
  return impl_->jacobian(r, l);
}

std::vector<std::string> World::object_names() const {
  std::vector<std::string> out;
  for (const auto& o : impl_->objects) out.push_back(o.spec.name);
  return out;
}

const ObjectSpec& World::object_spec(const std::string& object) const {
  return impl_->object(object).spec;
}

BodyMotion World::object_motion(const std::string& object) const {
  const auto& o = impl_->object(object);
  BodyMotion m;
  m.name = o.spec.name;
  m.fixed = o.spec.fixed();
  const Iso3 pose = impl_->object_world(o);
  m.pose = Pose::from(pose);
  if (o.body) {
    const Vec3 w = eig(o.body->getAngularVelocity());
    const Vec3 com = eig(o.body->getWorldTransform().getOrigin());
    m.angular_velocity = w;
    m.linear_velocity = eig(o.body->getLinearVelocity()) + w.cross(pose.translation() - com);
  }
  return m;
}

Pose World::object_pose(const std::string& object) const {
  return Pose::from(impl_->object_world(impl_->object(object)));
}

Pose World::object_frame(const std::string& object, const std::string& frame) const {
  const auto& o = impl_->object(object);
  for (const auto& f : o.spec.frames)
    if (f.name == frame) return Pose::from(impl_->object_world(o)) * f.pose;
  throw InputError("object '" + object + "' has no frame '" + frame + "'");
}

void World::set_object_pose(const std::string& object, const Pose& pose) {
  auto& o = impl_->object(object);
  if (!o.body) throw InputError("object '" + object + "' is a fixture and cannot move");
  if (!pose.position.allFinite() || !pose.orientation.coeffs().allFinite())
    throw InputError("object '" + object + "': pose is not finite");
  Pose p = pose;
  p.orientation.normalize();
  const btTransform t = bt(p.isometry() * o.object_in_body.inverse());
  o.body->setWorldTransform(t);
  o.body->setInterpolationWorldTransform(t);
  o.body->setLinearVelocity(btVector3(0, 0, 0));
  o.body->setAngularVelocity(btVector3(0, 0, 0));
  o.body->setInterpolationLinearVelocity(btVector3(0, 0, 0));
  o.body->setInterpolationAngularVelocity(btVector3(0, 0, 0));
  o.body->clearForces();
  o.body->activate(true);
}

std::vector<Contact> World::contacts() const {
  const Impl& w = *impl_;
  std::vector<Contact> out;
  btCollisionDispatcher& d = const_cast<btCollisionDispatcher&>(w.dispatcher);
  const int n = d.getNumManifolds();
  for (int i = 0; i < n; ++i) {
    const btPersistentManifold* m = d.getManifoldByIndexInternal(i);
    // One contact per touching pair of parts; impulses summed, the deepest point reported.
    std::map<std::pair<int, int>, Contact> per_part;
    for (int k = 0; k < m->getNumContacts(); ++k) {
      const btManifoldPoint& pt = m->getContactPoint(k);
      if (pt.getDistance() > kTouching) continue;
      const auto key = std::make_pair(pt.m_index0, pt.m_index1);
      auto it = per_part.find(key);
      if (it == per_part.end()) {
        Contact c;
        c.a = w.side(m->getBody0(), pt.m_index0);
        c.b = w.side(m->getBody1(), pt.m_index1);
        c.distance = 1e9;
        it = per_part.emplace(key, std::move(c)).first;
      }
      Contact& c = it->second;
      c.normal_impulse += pt.getAppliedImpulse();
      if (pt.getDistance() < c.distance) {
        c.distance = pt.getDistance();
        c.position = eig(pt.getPositionWorldOnB());
        c.normal = eig(pt.m_normalWorldOnB);
      }
    }
    for (auto& [key, c] : per_part) out.push_back(std::move(c));
  }
  return out;
}

const BodyMotion* Snapshot::object(std::string_view name) const {
  for (const auto& o : objects)
    if (o.name == name) return &o;
  return nullptr;
}

Snapshot World::snapshot() const {
  Snapshot s;
  s.t = time();
  for (const auto& o : impl_->objects) s.objects.push_back(object_motion(o.spec.name));
  for (const auto& r : impl_->robots) {
    if (r.finger_links.empty()) continue;
    GripperSnapshot g;
    g.robot = r.name;
    g.tcp = tcp_pose(r.name);
    g.width = gripper(r.name).width;
    g.target_width = r.gripper.width;
    g.finger_links = r.finger_link_names;
    s.grippers.push_back(std::move(g));
  }
  s.contacts = contacts();
  return s;
}

SceneState World::scene_state() const {
  SceneState s;
  s.t = time();
  const bool single = impl_->robots.size() == 1;
  for (const auto& r : impl_->robots) {
    ArmState a;
    a.name = single ? "" : r.name;
    const Iso3 tcp = impl_->link_world(r, r.tcp_link);
    a.position = tcp.translation();
    a.x0 = a.position;
    const Vec3 x = tcp.linear().col(0);
    a.psi = std::atan2(x.y(), x.x());
    const Eigen::MatrixXd J = impl_->jacobian(r, r.tcp_link);
    Eigen::VectorXd qd(static_cast<Eigen::Index>(r.arm_links.size()));
    for (std::size_t k = 0; k < r.arm_links.size(); ++k)
      qd[static_cast<Eigen::Index>(k)] = r.mb->getJointVel(r.arm_links[k]);
    a.velocity = (J * qd).head<3>();
    a.gripper_width = gripper(r.name).width;
    a.hand = hand_box(r.spec);
    s.arms.push_back(std::move(a));
  }
  for (const auto& o : impl_->objects) {
    const Pose p = Pose::from(impl_->object_world(o));
    ObjectState st;
    st.name = o.spec.name;
    st.position = p.position;
    st.size = o.spec.size > 0.0 ? o.spec.size : 0.01;
    st.psi = p.yaw();
    st.orientation =
        Eigen::Vector4d(p.orientation.x(), p.orientation.y(), p.orientation.z(), p.orientation.w());
    st.geometry = o.spec.geometry;
    s.objects.push_back(st);
    for (const auto& f : o.spec.frames) {
      const Pose fp = p * f.pose;
      ObjectState fs;
      fs.name = o.spec.name + "_" + f.name;
      fs.position = fp.position;
      fs.size = f.size;
      fs.psi = fp.yaw();
      fs.orientation = Eigen::Vector4d(fp.orientation.x(), fp.orientation.y(), fp.orientation.z(),
                                       fp.orientation.w());
      fs.parent = o.spec.name;
      fs.geometry = f.geometry;
      s.objects.push_back(fs);
    }
  }
  return s;
}

std::vector<VisualShape> World::visuals() const {
  std::vector<VisualShape> out;
  for (const auto& r : impl_->robots) {
    const RobotDescription& d = r.spec.description;
    for (std::size_t l = 0; l < d.links.size(); ++l) {
      if (d.links[l].visuals.empty()) continue;
      const Pose link = Pose::from(impl_->link_world(r, static_cast<int>(l)));
      for (const auto& v : d.links[l].visuals)
        out.push_back({v.shape, link * v.origin, v.appearance});
    }
  }
  for (const auto& o : impl_->objects) {
    const Pose p = Pose::from(impl_->object_world(o));
    for (const auto& part : o.spec.parts)
      out.push_back({part.shape, p * part.pose, part.appearance});
  }
  return out;
}

}  // namespace narrate::sim
