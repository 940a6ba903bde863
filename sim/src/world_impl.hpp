#pragma once
// The Bullet side of World, shared by its parts: the core (world.cpp: the Bullet world, lookups,
// shapes, stepping), the URDF -> multibody builder (multibody_builder.cpp), the objects
// (objects.cpp), arm control (arm_control.cpp) and the views (world_views.cpp). Private to
// narrate_sim: Bullet never reaches a public header.

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyGearConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "narrate/sim/world.hpp"

namespace narrate::sim {
namespace bullet {

inline btVector3 bt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Vec3 eig(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }
inline btQuaternion bt(const Quat& q) { return btQuaternion(q.x(), q.y(), q.z(), q.w()); }
inline Quat eig(const btQuaternion& q) { return Quat(q.w(), q.x(), q.y(), q.z()); }
inline btTransform bt(const Iso3& t) {
  return btTransform(bt(Quat(t.linear()).normalized()), bt(Vec3(t.translation())));
}
inline Iso3 eig(const btTransform& t) {
  Iso3 out = Iso3::Identity();
  out.linear() = eig(t.getRotation()).normalized().toRotationMatrix();
  out.translation() = eig(t.getOrigin());
  return out;
}

/// Mass, centre of mass and inertia (about the COM) of several pieces, in a common frame.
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

  /// Principal frame (rotation with det +1) and moments, floored so Bullet never sees zero.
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

/// Where a collision object came from, indexed by its user index.
struct ColliderInfo {
  BodyKind kind = BodyKind::Object;
  int body = -1;                         ///< robot or object index
  std::vector<std::string> child_parts;  ///< per compound child: URDF link or object part name
  std::vector<bool> child_finger;
};

/// How a robot's URDF links merge into multibody bodies (multibody_builder.cpp).
struct BodyLayout;

}  // namespace bullet

struct World::Impl {
  /// Where a URDF link sits on the multibody.
  struct LinkFrame {
    int bullet_link = -1;            ///< -1: the base
    Iso3 offset = Iso3::Identity();  ///< URDF link frame in the bullet link frame
  };

  /// Per multibody link, what gravity compensation and Jacobians need.
  struct BulletLink {
    int parent = -1;
    bool prismatic = false;
    Vec3 axis = Vec3::UnitZ();         ///< in the link frame
    Vec3 pivot_to_com = Vec3::Zero();  ///< in the link frame
    double mass = 0.0;
    int arm_index = -1;  ///< position in the arm joint vector, -1 for fingers
  };

  /// One arm: its multibody, constraints and motors, and the commands it is driven by.
  struct Robot {
    std::string name;
    RobotSpec spec;
    Pose base;
    std::unique_ptr<btMultiBody> mb;
    std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
    std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
    std::vector<std::unique_ptr<btMultiBodyJointMotor>> hold_motors;  ///< per arm joint
    std::vector<std::unique_ptr<btMultiBodyJointMotor>> finger_motors;
    /// A two-finger gripper's fingers move as one (q1 = q2): the Franka Hand and the 2F-85
    /// drive both from one actuator, so a held object stays centred between them.
    std::unique_ptr<btMultiBodyGearConstraint> finger_coupling;
    std::vector<LinkFrame> frames;  ///< per URDF link
    std::vector<BulletLink> links;
    std::vector<int> arm_links;     ///< bullet link per arm joint
    std::vector<int> finger_links;  ///< bullet link per finger joint
    std::vector<std::string> arm_joint_names;
    std::vector<std::string> finger_link_names;  ///< URDF child links of the finger joints
    std::vector<double> lower, upper, effort, damping;
    std::vector<double> command, applied;
    ControlMode mode = ControlMode::Torque;
    std::vector<double> hold_q;
    GripperCommand gripper;
    double finger_force = 0.0;
    double max_width = 0.0;
    int tcp_link = -1;
    int push_link = -2;  ///< bullet link of the external force; -2: none
    Vec3 push_force = Vec3::Zero();
  };

  /// One object: a rigid body when movable, a static collision object when a fixture.
  struct Object {
    ObjectSpec spec;
    std::unique_ptr<btCollisionObject> fixture;  ///< fixed objects
    std::unique_ptr<btRigidBody> body;           ///< movable objects
    Iso3 object_in_body = Iso3::Identity();      ///< object frame in the body (COM) frame
    Iso3 fixed_pose = Iso3::Identity();
  };

  explicit Impl(const WorldOptions& o);
  ~Impl();

  WorldOptions options;
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher;
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;  ///< owned; compounds refer to children
  std::vector<bullet::ColliderInfo> collider_info;
  std::vector<Robot> robots;
  std::vector<Object> objects;
  std::uint64_t tick = 0;
  mutable btAlignedObjectArray<btQuaternion> scratch_q;
  mutable btAlignedObjectArray<btVector3> scratch_v;

  // ---- lookup (world.cpp) ---------------------------------------------------------------------
  Robot& robot(const std::string& name);
  const Robot& robot(const std::string& name) const { return const_cast<Impl*>(this)->robot(name); }
  std::string robot_list() const;
  Object& object(const std::string& name);
  const Object& object(const std::string& name) const {
    return const_cast<Impl*>(this)->object(name);
  }

  // ---- shapes (world.cpp) ---------------------------------------------------------------------
  btCollisionShape* make_shape(const Shape& s);
  btCompoundShape* make_compound();

  // ---- robots: building (multibody_builder.cpp) -----------------------------------------------
  void add_robot(const std::string& name, const RobotSpec& spec, const Pose& base,
                 const std::vector<double>& q0);
  void build_multibody(Robot& r);
  void create_links(Robot& r, const bullet::BodyLayout& b);
  void add_joints(Robot& r, const bullet::BodyLayout& b);
  void add_colliders(Robot& r, const bullet::BodyLayout& b);

  // ---- robots: kinematics and control (arm_control.cpp) ---------------------------------------
  void update_kinematics(const Robot& r) const { r.mb->forwardKinematics(scratch_q, scratch_v); }
  Iso3 bullet_link_world(const Robot& r, int link) const {
    if (link < 0) return bullet::eig(r.mb->getBaseWorldTransform());
    return bullet::eig(r.mb->getLink(link).m_cachedWorldTransform);
  }
  Iso3 link_world(const Robot& r, int urdf_link) const {
    const LinkFrame& f = r.frames[urdf_link];
    return bullet_link_world(r, f.bullet_link) * f.offset;
  }
  std::vector<double> gravity_torques(const Robot& r) const;
  Eigen::MatrixXd jacobian(const Robot& r, int urdf_link) const;
  void set_mode_hold(Robot& r);
  void set_mode_torque(Robot& r);
  /// Applies the commanded torques (or the hold motors), the external push and the gripper.
  void apply_commands(Robot& r);
  /// Reads back what the last step applied: finger force and the hold motors' torques.
  void read_back(Robot& r);
  std::vector<double> joint_positions(const Robot& r) const {
    std::vector<double> q;
    for (int l : r.arm_links) q.push_back(r.mb->getJointPos(l));
    return q;
  }

  // ---- objects (objects.cpp) ------------------------------------------------------------------
  void add_object(const ObjectSpec& spec);
  Iso3 object_world(const Object& o) const {
    if (o.body) return bullet::eig(o.body->getWorldTransform()) * o.object_in_body;
    return o.fixed_pose;
  }

  // ---- views (world_views.cpp) ----------------------------------------------------------------
  ContactSide side(const btCollisionObject* obj, int child) const;
};

}  // namespace narrate::sim
