#pragma once
// The physics world: a table-top scene in Bullet (double precision, Featherstone multibodies for
// the arms), stepped at a fixed rate. Everything crossing this interface is a plain value: what
// objects are made of in object_spec.hpp, what one step looks like (contacts, motions) in
// snapshot.hpp, the arms' commands and states here.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/sim/geometry.hpp"
#include "narrate/sim/object_spec.hpp"
#include "narrate/sim/robot_description.hpp"
#include "narrate/sim/snapshot.hpp"

namespace narrate::sim {

/// Joint-space state of one arm (the non-finger movable joints, in depth-first order).
struct JointState {
  std::vector<double> position;  ///< rad or m
  std::vector<double> velocity;  ///< rad/s or m/s
  std::vector<double> torque;    ///< applied in the last step (after limits), N m or N
};

/// Gripper command: target opening width (m) and the most force each finger may push with (N).
struct GripperCommand {
  double width = 0.08;
  double max_force = 70.0;
};

/// Gripper state: measured width and its rate, the active command, and the finger force used in
/// the last step (N, per finger).
struct GripperState {
  bool present = false;
  double width = 0.0;
  double width_velocity = 0.0;
  GripperCommand command;
  double force = 0.0;
  double max_width = 0.0;
};

/// How an arm is driven: by the torque commands, or held still (after a refused command or on
/// request) by stiff joint motors plus gravity compensation.
enum class ControlMode { Torque, Hold };

/// The answer to a command: refused commands leave the arm held; accepted ones may be clamped
/// to the limits.
struct CommandStatus {
  bool accepted = true;
  bool clamped = false;
  std::string message;
};

/// Physics settings. Defaults are the tuned values the tests and benchmarks use.
struct WorldOptions {
  double time_step = 1e-3;  ///< s (1 kHz)
  Vec3 gravity{0.0, 0.0, -9.81};
  int solver_iterations = 30;
  double finger_friction = 1.0;  ///< finger pads (rubber); links use `link_friction`
  double link_friction = 0.5;
  /// Torsional friction of the finger pads (m; Bullet multiplies it with the object's): a pad's
  /// contact patch resists twisting, which a few contact points alone would not.
  double finger_spinning_friction = 0.1;
};

/// A Bullet world with arms, objects and fixtures. Not copyable; movable. Deterministic: the same
/// construction and the same command sequence give bit-identical trajectories.
class World {
 public:
  explicit World(WorldOptions options = {});
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // --- building -------------------------------------------------------------------------------
  /// Adds an arm with its base at `base` (world) and arm joints at `q0` (home when empty).
  /// Throws InputError on a duplicate name, a wrong-size q0 or an unusable description.
  void add_robot(const std::string& name, const RobotSpec& spec, const Pose& base,
                 const std::vector<double>& q0 = {});
  /// Adds an object or fixture; throws InputError on a duplicate name or a bad spec.
  void add_object(const ObjectSpec& spec);

  // --- time -----------------------------------------------------------------------------------
  /// Advances `ticks` physics steps, applying the current commands at every one.
  void step(int ticks = 1);
  double time() const;
  std::uint64_t ticks() const;
  double time_step() const;

  // --- robots ---------------------------------------------------------------------------------
  std::vector<std::string> robot_names() const;
  const RobotSpec& robot_spec(const std::string& robot) const;
  Pose base_pose(const std::string& robot) const;
  /// Names of the arm joints (the order of every joint vector of this robot).
  std::vector<std::string> arm_joint_names(const std::string& robot) const;
  JointState joint_state(const std::string& robot) const;
  /// Sets the joint torques applied from the next step on (held until the next command).
  /// Non-finite values or a wrong size are refused and the arm is held where it is; values
  /// beyond the URDF effort limits are clamped.
  CommandStatus set_joint_torques(const std::string& robot, std::span<const double> torques);
  /// Holds the arm at its current posture until the next accepted torque command.
  void hold(const std::string& robot);
  ControlMode control_mode(const std::string& robot) const;
  /// Torques that cancel gravity on the arm's own links (fingers included, payload not), at the
  /// current posture. Adding them to a command is what "gravity compensated" means here.
  std::vector<double> gravity_torques(const std::string& robot) const;
  /// Places the arm at `q` with zero velocity (scene setup, tests). Clamps to the limits.
  void set_joint_positions(const std::string& robot, const std::vector<double>& q);
  /// Commands the gripper; refused (unchanged) on non-finite or negative values.
  CommandStatus set_gripper(const std::string& robot, const GripperCommand& command);
  GripperState gripper(const std::string& robot) const;
  /// Applies an external force (N, world frame) at the centre of mass of the Bullet body that
  /// carries URDF `link`, at every step until changed; zero removes it. Disturbance tests use
  /// it (a push on the hand). Throws InputError on an unknown link or a non-finite force.
  void set_external_force(const std::string& robot, const std::string& link, const Vec3& force);
  /// World pose of any URDF link (also those merged away by fixed joints).
  Pose link_pose(const std::string& robot, const std::string& link) const;
  /// World pose of the tool centre point.
  Pose tcp_pose(const std::string& robot) const;
  /// Geometric Jacobian (rows: linear xyz, angular xyz; world frame) of a link frame's origin
  /// with respect to the arm joints.
  Eigen::MatrixXd jacobian(const std::string& robot, const std::string& link) const;

  // --- objects --------------------------------------------------------------------------------
  std::vector<std::string> object_names() const;
  const ObjectSpec& object_spec(const std::string& object) const;
  BodyMotion object_motion(const std::string& object) const;
  Pose object_pose(const std::string& object) const;
  /// World pose of a named frame of an object.
  Pose object_frame(const std::string& object, const std::string& frame) const;
  /// Teleports a movable object (zero velocity); used to set up and to build final states.
  void set_object_pose(const std::string& object, const Pose& pose);

  // --- judging and viewing --------------------------------------------------------------------
  /// Contacts of the last step (touching or penetrating pairs).
  std::vector<Contact> contacts() const;
  Snapshot snapshot() const;
  /// The scene as the planner and the MPC see it: each arm's TCP, yaw, width; each object.
  SceneState scene_state() const;
  /// Every visible shape, posed in the world, for the renderer.
  std::vector<VisualShape> visuals() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace narrate::sim
