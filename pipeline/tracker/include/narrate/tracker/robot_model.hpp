#pragma once
// A serial arm's kinematics and rigid-body dynamics built from its URDF (urdfdom -> KDL):
// forward kinematics, Jacobian, joint-space inertia, Coriolis and gravity, in the world frame.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace narrate::tracker {

/// Limits of one joint as the URDF states them.
struct JointLimits {
  double lower = -3.14;     ///< rad (m for prismatic)
  double upper = 3.14;
  double velocity = 2.0;    ///< rad/s
  double effort = 50.0;     ///< N m
};

/// Which part of the URDF forms the controlled chain, and where the tool centre point is.
struct ChainSpec {
  std::string base_link;   ///< "" = the URDF's root link
  std::string tip_link;    ///< required: the last link of the chain (e.g. the hand)
  Eigen::Isometry3d tip_to_tcp = Eigen::Isometry3d::Identity();  ///< tool centre point offset
  Eigen::Isometry3d world_to_base = Eigen::Isometry3d::Identity();  ///< where the base stands
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  ///< world frame
};

/// Kinematic/dynamic model of one arm; cheap to copy the handle, not thread-safe per instance.
class RobotModel {
 public:
  /// Parses URDF text; throws InputError naming the element (missing link/joint, negative
  /// mass, non-positive inertia, bad limits, a mesh that does not exist, ...).
  static RobotModel from_urdf(const std::string& urdf_xml, const ChainSpec& spec,
                              const std::string& source = "urdf");
  static RobotModel from_urdf_file(const std::string& path, const ChainSpec& spec);

  int dof() const;
  const std::vector<std::string>& joint_names() const;
  const std::vector<JointLimits>& limits() const;
  const ChainSpec& spec() const;

  /// World pose of the tool centre point.
  Eigen::Isometry3d forward(const Eigen::VectorXd& q) const;
  /// Geometric Jacobian at the TCP in the world frame: rows [linear; angular].
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(const Eigen::VectorXd& q) const;
  /// d(J)/dt * qd at the TCP, world frame, [linear; angular].
  Eigen::Matrix<double, 6, 1> jacobian_dot_qdot(const Eigen::VectorXd& q,
                                                const Eigen::VectorXd& qd) const;
  Eigen::MatrixXd mass_matrix(const Eigen::VectorXd& q) const;
  /// C(q, qd) qd.
  Eigen::VectorXd coriolis(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const;
  Eigen::VectorXd gravity(const Eigen::VectorXd& q) const;
  /// Joint accelerations for torques (forward dynamics), for testing and simulation.
  Eigen::VectorXd forward_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                   const Eigen::VectorXd& tau) const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace narrate::tracker
