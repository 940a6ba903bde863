#pragma once
// A robot as a URDF describes it, parsed by urdfdom and checked: links with inertia and
// geometry, joints with limits. Plain values; no urdfdom or Bullet types leak out.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/sim/geometry.hpp"

namespace narrate::sim {

/// Mass properties of one link: mass (kg), centre of mass and inertia about it (kg m^2), both
/// in the link frame.
struct Inertial {
  double mass = 0.0;
  Vec3 com = Vec3::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};

/// A shape attached to a link, placed by `origin` in the link frame.
struct LinkShape {
  Shape shape;
  Pose origin;
  Appearance appearance;
};

/// One URDF link.
struct Link {
  std::string name;
  std::optional<Inertial> inertial;
  std::vector<LinkShape> collisions;
  std::vector<LinkShape> visuals;
  int parent_joint = -1;          ///< index into RobotDescription::joints; -1 for the root
  std::vector<int> child_joints;  ///< in document order
};

/// URDF joint types this simulator supports.
enum class JointType { Revolute, Continuous, Prismatic, Fixed };

/// Joint limits as the URDF gives them (rad or m, rad/s or m/s, N m or N).
struct JointLimits {
  double lower = 0.0, upper = 0.0;
  double velocity = 0.0;
  double effort = 0.0;
  bool bounded = false;  ///< false for continuous joints
};

/// One URDF joint: `origin` places the child link frame in the parent link frame at q = 0;
/// `axis` is a unit vector in the child frame.
struct Joint {
  std::string name;
  JointType type = JointType::Fixed;
  int parent_link = -1;
  int child_link = -1;
  Pose origin;
  Vec3 axis = Vec3::UnitZ();
  JointLimits limits;
  double damping = 0.0;  ///< viscous, N m s/rad or N s/m
  bool movable() const { return type != JointType::Fixed; }
};

/// A whole robot tree. Joints are in depth-first order from the root (siblings in document order).
struct RobotDescription {
  std::string name;
  std::string source;  ///< file or label used in messages
  std::vector<Link> links;
  std::vector<Joint> joints;
  int root_link = 0;

  int link_index(std::string_view link) const;    ///< -1 when absent
  int joint_index(std::string_view joint) const;  ///< -1 when absent
  /// Movable joints in depth-first order.
  std::vector<int> movable_joints() const;
  /// Joints from the root down to `link` (all types), root first.
  std::vector<int> path_to(int link) const;
  /// The link's pose in the root frame at the given movable-joint positions (indexed like
  /// movable_joints()).
  Pose link_pose(int link, const std::vector<double>& q) const;
};

/// Where meshes given as `package://NAME/...` are looked for (besides the URDF's ancestors).
struct UrdfOptions {
  std::vector<std::string> package_paths;
};

/// Parses and checks a URDF file with the one URDF validator (narrate/urdf/validator.hpp).
/// Throws narrate::InputError naming the element and line on a malformed file, an unknown
/// element, a dangling or missing joint, a non-positive mass, an impossible inertia, an
/// unsupported joint type, or a mesh that cannot be found or read (STL meshes are supported).
RobotDescription load_urdf(const std::string& path, const UrdfOptions& options = {});

/// The same from text; `base_dir` resolves relative mesh paths, `source` names it in messages.
RobotDescription parse_urdf(std::string_view xml, const std::string& base_dir,
                            const std::string& source, const UrdfOptions& options = {});

/// How the world drives one robot: which joints are fingers (a parallel gripper), which frame is
/// the tool centre point, the home posture, and the gripper's limits.
struct RobotSpec {
  RobotDescription description;
  std::string urdf;                        ///< the URDF text `description` was parsed from
  std::vector<std::string> finger_joints;  ///< prismatic; opening width = sum of their positions
  std::string tcp_link;                    ///< frame reported as the gripper position
  std::vector<double> home;                ///< arm joint positions (non-finger movable joints)
  double max_grasp_force = 70.0;           ///< N per finger
  double finger_speed = 0.05;              ///< m/s per finger

  /// The arm's joints: the movable joints that are not fingers, in depth-first order (the
  /// order of home, of joint states and of commands).
  std::vector<int> arm_joints() const;
  /// The gripper's full opening: its fingers' upper limits summed, m (0 without fingers).
  double max_opening() const;
};

/// Directory holding the robot descriptions shipped with the project (sim/robots).
std::string robots_dir();

/// The Franka Emika Panda with its hand (sim/robots/panda.urdf): fingers, TCP `panda_hand_tcp`,
/// home = the "ready" posture (gripper pointing down).
RobotSpec panda_spec();

/// The robot models shipped in robots_dir(): the names of its URDF files, sorted ("panda", ...).
std::vector<std::string> robot_names();
/// The model `name`: the Panda's own spec; the UR5e with the parallel gripper of
/// robots_dir()/grippers/parallel_85.urdf at its flange, gripper down at home; any other arm's
/// generic_spec(). Throws InputError naming the known models for another name.
RobotSpec robot_spec(const std::string& name);

/// A spec for any arm: fingers are the prismatic joints whose name contains "finger", the TCP is
/// the deepest link, home is the mid-range (or zero) posture.
RobotSpec generic_spec(RobotDescription description);

}  // namespace narrate::sim
