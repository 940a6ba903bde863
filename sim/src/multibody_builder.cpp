// The URDF -> Bullet multibody builder. Arms become Featherstone multibodies: links joined by
// fixed joints are merged into one rigid body (fewer bodies, same physics), each body's frame is
// its principal inertia frame at the centre of mass (what btMultiBody expects), and every URDF
// link keeps a fixed offset from its body so any link can still be asked for.

#include <cmath>
#include <set>

#include "narrate/core/error.hpp"
#include "world_impl.hpp"

namespace narrate::sim {

using bullet::bt;
using bullet::MassProps;

/// How the URDF's links become bodies: the root and every link whose parent joint moves head a
/// body; links behind fixed joints join their parent's body. Per body, its mass properties and
/// its bullet frame (the principal frame at the centre of mass) in the head link's frame.
struct bullet::BodyLayout {
  std::vector<int> body_of;          ///< per URDF link
  std::vector<Iso3> in_head;         ///< per URDF link: its frame in its head's frame
  std::vector<int> heads;            ///< per body: the head link
  std::vector<int> order;            ///< URDF links, parents before children (depth-first)
  std::vector<MassProps> props;      ///< per body, in its head frame
  std::vector<Iso3> bullet_in_head;  ///< per body
  std::vector<Vec3> moments;         ///< per body: principal moments of inertia
};

namespace {

using bullet::BodyLayout;

// Links depth-first from the root, children in their URDF order.
std::vector<int> depth_first(const RobotDescription& d) {
  std::vector<int> order;
  std::vector<int> stack{d.root_link};
  while (!stack.empty()) {
    const int l = stack.back();
    stack.pop_back();
    order.push_back(l);
    const auto& kids = d.links[l].child_joints;
    for (auto it = kids.rbegin(); it != kids.rend(); ++it)
      stack.push_back(d.joints[*it].child_link);
  }
  return order;
}

// Bodies: the root, and every link whose parent joint moves. Members: links merged into them.
void merge_fixed_links(const RobotDescription& d, BodyLayout& b) {
  b.body_of.assign(d.links.size(), -1);
  b.in_head.assign(d.links.size(), Iso3::Identity());
  b.order = depth_first(d);
  for (int l : b.order) {
    const int pj = d.links[l].parent_joint;
    if (pj < 0 || d.joints[pj].movable()) {
      b.body_of[l] = static_cast<int>(b.heads.size());
      b.heads.push_back(l);
    } else {
      const int parent = d.joints[pj].parent_link;
      b.body_of[l] = b.body_of[parent];
      b.in_head[l] = b.in_head[parent] * d.joints[pj].origin.isometry();
    }
  }
}

// Mass properties per body, in its head frame; the bullet frame is the principal frame.
void principal_frames(const RobotDescription& d, BodyLayout& b) {
  const std::size_t nbodies = b.heads.size();
  b.props.assign(nbodies, MassProps{});
  for (int l : b.order) {
    if (!d.links[l].inertial) continue;
    const Inertial& in = *d.links[l].inertial;
    const Eigen::Matrix3d R = b.in_head[l].linear();
    b.props[b.body_of[l]].add(in.mass, b.in_head[l] * in.com, R * in.inertia * R.transpose());
  }
  b.bullet_in_head.assign(nbodies, Iso3::Identity());
  b.moments.assign(nbodies, Vec3::Zero());
  for (std::size_t i = 0; i < nbodies; ++i) {
    if (b.props[i].mass > 0.0) {
      const auto [R, m] = b.props[i].principal();
      b.bullet_in_head[i].linear() = R;
      b.bullet_in_head[i].translation() = b.props[i].com;
      b.moments[i] = m;
    }
  }
}

// Every moving link, together with the links fixed to it, must have mass.
void check_masses(const RobotDescription& d) {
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

// Everything that can be wrong with a robot is checked before anything enters the Bullet world.
// Returns the initial arm posture (`q0`, or the spec's home when empty).
const std::vector<double>& checked_posture(const std::string& name, const RobotSpec& spec,
                                           const Pose& base, const std::vector<double>& q0) {
  if (!base.position.allFinite() || !base.orientation.coeffs().allFinite())
    throw InputError("robot '" + name + "': base pose is not finite");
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
  const std::size_t arm_joints = spec.arm_joints().size();
  if (arm_joints == 0) throw InputError(d.source + ": the robot has no movable arm joint");
  const std::vector<double>& q = q0.empty() ? spec.home : q0;
  if (q.size() != arm_joints)
    throw InputError("robot '" + name + "': " + std::to_string(q.size()) +
                     " initial joint positions given, the arm has " + std::to_string(arm_joints) +
                     " joints");
  for (double v : q)
    if (!std::isfinite(v)) throw InputError("robot '" + name + "': initial posture not finite");
  check_masses(d);
  return q;
}

}  // namespace

void World::Impl::add_robot(const std::string& name, const RobotSpec& spec, const Pose& base,
                            const std::vector<double>& q0) {
  for (const auto& r : robots)
    if (r.name == name) throw InputError("robot '" + name + "' is already in the world");
  const std::vector<double>& q = checked_posture(name, spec, base, q0);
  Robot r;
  r.name = name;
  r.spec = spec;
  r.base = base;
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

void World::Impl::build_multibody(Robot& r) {
  const RobotDescription& d = r.spec.description;
  BodyLayout b;
  merge_fixed_links(d, b);
  principal_frames(d, b);
  r.frames.resize(d.links.size());
  for (std::size_t l = 0; l < d.links.size(); ++l) {
    const int body = b.body_of[l];
    r.frames[l].bullet_link = body - 1;  // body 0 is the base
    r.frames[l].offset = b.bullet_in_head[body].inverse() * b.in_head[l];
  }
  create_links(r, b);
  add_joints(r, b);
  add_colliders(r, b);
}

// The multibody itself: one link per moving joint, in the bullet (principal) frames.
void World::Impl::create_links(Robot& r, const BodyLayout& b) {
  const RobotDescription& d = r.spec.description;
  const int nlinks = static_cast<int>(b.heads.size()) - 1;
  r.mb = std::make_unique<btMultiBody>(nlinks, std::max(b.props[0].mass, 0.0), bt(b.moments[0]),
                                       /*fixedBase=*/true, /*canSleep=*/false);
  r.links.resize(nlinks);
  for (int body = 1; body <= nlinks; ++body) {
    const int head = b.heads[body];
    const Joint& j = d.joints[d.links[head].parent_joint];
    const int parent_body = b.body_of[j.parent_link];
    // Joint frame (= head frame at q = 0) in the parent's bullet frame.
    const Iso3 joint_in_parent = r.frames[j.parent_link].offset * j.origin.isometry();
    const Iso3& C = b.bullet_in_head[body];
    const Eigen::Matrix3d R_pc = joint_in_parent.linear() * C.linear();
    const btQuaternion rot_parent_to_this = bt(Quat(R_pc.transpose()).normalized());
    const Vec3 axis = C.linear().transpose() * j.axis;
    const Vec3 parent_com_to_pivot = joint_in_parent.translation();
    const Vec3 pivot_to_com = C.linear().transpose() * C.translation();
    const int i = body - 1;
    const double mass = b.props[body].mass;
    if (j.type == JointType::Prismatic) {
      r.mb->setupPrismatic(i, mass, bt(b.moments[body]), parent_body - 1, rot_parent_to_this,
                           bt(axis), bt(parent_com_to_pivot), bt(pivot_to_com), true);
    } else {
      r.mb->setupRevolute(i, mass, bt(b.moments[body]), parent_body - 1, rot_parent_to_this,
                          bt(axis), bt(parent_com_to_pivot), bt(pivot_to_com), true);
    }
    BulletLink& bl = r.links[i];
    bl.parent = parent_body - 1;
    bl.prismatic = j.type == JointType::Prismatic;
    bl.axis = axis;
    bl.pivot_to_com = pivot_to_com;
    bl.mass = mass;
  }
  r.mb->finalizeMultiDof();
  r.mb->setBaseWorldTransform(bt(r.base.isometry() * b.bullet_in_head[0]));
  r.mb->setHasSelfCollision(false);
  r.mb->setLinearDamping(0.0);
  r.mb->setAngularDamping(0.0);
  r.mb->setUseGyroTerm(true);
  r.mb->setMaxCoordinateVelocity(100.0);
  world.addMultiBody(r.mb.get());
}

// Arm joints and fingers in depth-first order: limits, hold and finger motors, the TCP.
void World::Impl::add_joints(Robot& r, const BodyLayout& b) {
  const RobotDescription& d = r.spec.description;
  std::set<int> finger_joints;
  for (const auto& f : r.spec.finger_joints) finger_joints.insert(d.joint_index(f));
  for (int j : d.movable_joints()) {
    const Joint& joint = d.joints[j];
    const int link = b.body_of[joint.child_link] - 1;
    const double lo = joint.limits.bounded ? joint.limits.lower : -1e9;
    const double hi = joint.limits.bounded ? joint.limits.upper : 1e9;
    if (finger_joints.count(j)) {
      r.finger_links.push_back(link);
      r.finger_link_names.push_back(d.links[joint.child_link].name);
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
  r.max_width = r.spec.max_opening();
  r.command.assign(r.arm_links.size(), 0.0);
  r.applied.assign(r.arm_links.size(), 0.0);
  for (int l : r.arm_links) {
    r.hold_motors.push_back(std::make_unique<btMultiBodyJointMotor>(r.mb.get(), l, 0.0, 0.0));
  }
  for (int l : r.finger_links) {
    r.finger_motors.push_back(std::make_unique<btMultiBodyJointMotor>(r.mb.get(), l, 0.0, 0.0));
    world.addMultiBodyConstraint(r.finger_motors.back().get());
  }
  if (r.finger_links.size() == 2) {
    const btVector3 zero(0, 0, 0);
    const btMatrix3x3 same = btMatrix3x3::getIdentity();
    r.finger_coupling = std::make_unique<btMultiBodyGearConstraint>(
        r.mb.get(), r.finger_links[0], r.mb.get(), r.finger_links[1], zero, zero, same, same);
    r.finger_coupling->setGearRatio(-1.0);  // velocities equal: q1 - q2 stays 0
    r.finger_coupling->setErp(0.2);
    r.finger_coupling->setMaxAppliedImpulse(1e3);
    world.addMultiBodyConstraint(r.finger_coupling.get());
  }
  r.tcp_link =
      r.spec.tcp_link.empty() ? static_cast<int>(b.order.back()) : d.link_index(r.spec.tcp_link);
}

// Colliders: one compound per body holding its members' collision shapes.
void World::Impl::add_colliders(Robot& r, const BodyLayout& b) {
  const RobotDescription& d = r.spec.description;
  std::set<int> finger_link_set;
  for (const auto& f : r.spec.finger_joints) {
    // The finger's child link and everything fixed to it.
    const int child = d.joints[d.joint_index(f)].child_link;
    for (int l : b.order)
      if (b.body_of[l] == b.body_of[child]) finger_link_set.insert(l);
  }
  const int robot_index = static_cast<int>(robots.size()) - 1;
  for (std::size_t body = 0; body < b.heads.size(); ++body) {
    btCompoundShape* compound = nullptr;
    bullet::ColliderInfo info;
    info.kind = BodyKind::Robot;
    info.body = robot_index;
    for (int l : b.order) {
      if (b.body_of[l] != static_cast<int>(body)) continue;
      for (const LinkShape& s : d.links[l].collisions) {
        if (!compound) compound = make_compound();
        const Iso3 t = r.frames[l].offset * s.origin.isometry();
        compound->addChildShape(bt(t), make_shape(s.shape));
        info.child_parts.push_back(d.links[l].name);
        info.child_finger.push_back(finger_link_set.count(l) > 0);
      }
    }
    if (!compound) continue;
    const int link = static_cast<int>(body) - 1;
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

}  // namespace narrate::sim
