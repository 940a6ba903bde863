#pragma once
// The scene as the language and control layers see it: arms (gripper state) and objects.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace narrate {

using Vec3 = Eigen::Vector3d;

/// One arm's end-effector state in the MPC's simplified model (paper eq. 9: x, y, z, psi).
struct ArmState {
  std::string name;                 ///< "" for the single arm, else "left" / "right"
  Vec3 position = Vec3::Zero();     ///< x: gripper tool centre point, world frame, m
  double psi = 0.0;                 ///< yaw about world z, rad
  Vec3 x0 = Vec3::Zero();           ///< position when the current formulation was applied
  Vec3 velocity = Vec3::Zero();     ///< dx, m/s
  double gripper_width = 0.08;      ///< finger opening, m
};

/// One object the Optimization Designer may refer to (`name.position`, `.size`, `.psi`).
struct ObjectState {
  std::string name;
  Vec3 position = Vec3::Zero();                      ///< centre, world frame, m
  double size = 0.0;                                 ///< characteristic size (cube edge), m
  double psi = 0.0;                                  ///< yaw about world z, rad
  Eigen::Vector4d orientation{0.0, 0.0, 0.0, 1.0};  ///< quaternion (x, y, z, w)
};

/// Arms and objects at one instant of sim time.
struct SceneState {
  double t = 0.0;
  std::vector<ArmState> arms;
  std::vector<ObjectState> objects;

  const ArmState* arm(std::string_view name) const;
  ArmState* arm(std::string_view name);
  const ObjectState* object(std::string_view name) const;
  std::vector<std::string> arm_names() const;
  std::vector<std::string> object_names() const;
};

/// Suffix the dialect appends to per-arm names: "" -> "", "left" -> "_left".
std::string arm_suffix(std::string_view arm);

/// Checks arm and object names and values (finite, sizes > 0); throws InputError on the first
/// problem, naming it (e.g. "objects[2].size: must be > 0, found -1").
void validate_scene(const SceneState& scene);

}  // namespace narrate
