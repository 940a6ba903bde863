#pragma once
// Keep-out spheres of a compiled formulation: its collision-style inequalities that are exactly
// ||x_arm - p|| >= r (written `r - ca.norm_2(x - p)`, `r**2 - ca.sumsqr(x - p)`, a positive
// multiple of either inside the norm), with p and r any expressions of the scene, for a viewer
// to draw. Recognised from the expression graph, never guessed from the text: an inequality
// that is not exactly a sphere about one arm's position is left out.

#include <memory>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/dialect/formulation.hpp"

namespace narrate::dialect {

/// One keep-out sphere at a scene's values: the arm's gripper points stay outside it.
struct KeepOutSphere {
  std::string field;  ///< "inequality_constraints[1]"
  int element = 0;    ///< element of a vector-valued constraint
  std::string arm;    ///< "" for the single arm
  Vec3 centre = Vec3::Zero();
  double radius = 0.0;  ///< m, > 0
};

/// The inequalities of one formulation that are spheres, recognised once; at() evaluates them.
class KeepOutShapes {
 public:
  /// Recognises the spheres among `f`'s inequalities (its graph is copied, never changed).
  explicit KeepOutShapes(const Formulation& f);
  ~KeepOutShapes();
  KeepOutShapes(KeepOutShapes&&) noexcept;
  KeepOutShapes& operator=(KeepOutShapes&&) noexcept;

  /// How many inequalities are spheres.
  std::size_t size() const;
  /// The spheres at the scene's values (arms' x0, objects, t); one whose radius is not > 0
  /// there (the inequality holds everywhere) is left out, as are all when the scene lacks a
  /// name the formulation uses. Not thread-safe: one evaluator, reused.
  std::vector<KeepOutSphere> at(const SceneState& scene);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace narrate::dialect
