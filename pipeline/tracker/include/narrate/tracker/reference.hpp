#pragma once
// The Trajectory Generator's plan for one arm as a time-parameterised Cartesian reference.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace narrate::tracker {

using Vec3 = Eigen::Vector3d;

/// Positions and yaws at t0 + k dt, k = 0 .. N (k = 0: where the arm was when the plan was
/// made); the motion between two points is at constant velocity, as in the MPC's model.
struct ReferencePlan {
  double t0 = 0.0;
  double dt = 0.05;
  std::vector<Vec3> positions;
  std::vector<double> yaws;

  /// Empty string when usable, else what is wrong ("positions[3] is not finite", ...).
  std::string validate() const;
};

/// The reference at one instant.
struct CartesianReference {
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  double yaw = 0.0;
  double yaw_rate = 0.0;
  bool beyond_end = false;  ///< past the last point: holding it
};

/// Samples a plan; before t0 it returns the first point, after the end the last one at rest.
CartesianReference sample(const ReferencePlan& plan, double t);

}  // namespace narrate::tracker
