#pragma once
// The scene as the language and control layers see it: arms (gripper state) and objects.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace narrate {

using Vec3 = Eigen::Vector3d;

/// A box in some frame: its centre and half sizes along the frame's axes, m. Zero half sizes:
/// not described.
struct Box {
  Vec3 centre = Vec3::Zero();
  Vec3 half_extents = Vec3::Zero();
  bool described() const { return !half_extents.isZero(); }
  bool operator==(const Box&) const = default;
};

/// One arm's end-effector state in the MPC's simplified model (paper eq. 9: x, y, z, psi).
struct ArmState {
  std::string name;              ///< "" for the single arm, else "left" / "right"
  Vec3 position = Vec3::Zero();  ///< x: gripper tool centre point, world frame, m
  double psi = 0.0;              ///< yaw about world z, rad
  Vec3 x0 = Vec3::Zero();        ///< position when the current formulation was applied
  Vec3 velocity = Vec3::Zero();  ///< dx, m/s
  double gripper_width = 0.08;   ///< finger opening, m
  /// The hand's box (fingers excluded) in the gripper frame: x along psi, y the fingers' closing
  /// axis, z the approach direction (down when the gripper points down).
  Box hand;
};

/// An object's shape as the planner is told it, in the object's frame (x along its yaw); every
/// field optional (zero: not described). Geometry travels as data, never as copied constants.
struct ObjectGeometry {
  Box box;                    ///< bounding box of the object's solid parts
  double rim_height = 0.0;    ///< a container: top of its wall above the frame, m
  double floor_height = 0.0;  ///< a container: its inside floor above the frame, m
  double inner_radius = 0.0;  ///< a round container: inside of its wall, m
  double outer_radius = 0.0;  ///< a round container or plate (a burner): outside radius, m
  Box basin;                  ///< an open basin's inside (a sink; its frame at the opening)
  bool described() const { return *this != ObjectGeometry{}; }
  bool operator==(const ObjectGeometry&) const = default;
};

/// One object the Optimization Designer may refer to (`name.position`, `.size`, `.psi`).
struct ObjectState {
  std::string name;
  Vec3 position = Vec3::Zero();                     ///< centre, world frame, m
  double size = 0.0;                                ///< characteristic size (cube edge), m
  double psi = 0.0;                                 ///< yaw about world z, rad
  Eigen::Vector4d orientation{0.0, 0.0, 0.0, 1.0};  ///< quaternion (x, y, z, w)
  std::string parent;  ///< the object this is a frame of ("pan" for "pan_handle"), else ""
  ObjectGeometry geometry;
  // Where the pose came from. Ground truth is always current and leaves the defaults; an
  // estimate (perception) says when it was last observed, by whom and how sure it is.
  double stamp = -1.0;               ///< sim time of its newest observation, s; < 0: current
  double confidence = 1.0;           ///< 0 .. 1
  std::vector<std::string> cameras;  ///< the cameras whose views it comes from
  bool held = false;   ///< carried by a hand: the pose follows the hand between observations
  bool stale = false;  ///< not observed for longer than perception trusts an estimate
};

/// The bounds the controller keeps whatever a formulation says, as the planner is told them
/// (0: not told).
struct MotionLimits {
  double max_speed = 0.0;     ///< per axis of each gripper, m/s
  double max_yaw_rate = 0.0;  ///< rad/s
  bool operator==(const MotionLimits&) const = default;
};

/// Arms and objects at one instant of sim time.
struct SceneState {
  double t = 0.0;
  std::vector<ArmState> arms;
  std::vector<ObjectState> objects;

  const ArmState* arm(std::string_view name) const;
  ArmState* arm(std::string_view name);
  const ObjectState* object(std::string_view name) const;
  /// The same as object(): the accessor the planner's rules read geometry through.
  const ObjectState* find(std::string_view name) const { return object(name); }
  std::vector<std::string> arm_names() const;
  std::vector<std::string> object_names() const;
  /// The objects that are frames of `parent` ("pan" -> pan_handle_left, pan_handle_right).
  std::vector<std::string> frames_of(std::string_view parent) const;
};

/// Suffix the dialect appends to per-arm names: "" -> "", "left" -> "_left".
std::string arm_suffix(std::string_view arm);

/// Checks arm and object names and values (finite, sizes > 0, geometry not negative, a parent
/// that is another object); throws InputError on the first problem, naming it (e.g.
/// "objects[2].size: must be > 0, found -1").
void validate_scene(const SceneState& scene);

}  // namespace narrate
