#pragma once
// A serial arm's kinematics and rigid-body dynamics built from its URDF (urdfdom -> KDL):
// forward kinematics, Jacobian, joint-space inertia, Coriolis and gravity, in the world frame.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "narrate/urdf/validator.hpp"

namespace narrate::tracker {

/// Most moving joints an arm chain may have: the 1 kHz path keeps its vectors and matrices in
/// fixed storage of this size (no heap).
inline constexpr int kMaxJoints = 8;
/// Joint-space vector (size = the model's dof) in fixed storage.
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxJoints, 1>;
/// Joint-space square matrix in fixed storage.
using JointMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxJoints, kMaxJoints>;
/// Task Jacobian (6 x dof), rows [linear; angular], in fixed storage.
using TaskJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxJoints>;
/// A twist or a task-space acceleration, [linear; angular].
using Vector6 = Eigen::Matrix<double, 6, 1>;

/// Limits of one joint as the URDF states them.
struct JointLimits {
  double lower = -3.14;  ///< rad (m for prismatic)
  double upper = 3.14;
  double velocity = 2.0;  ///< rad/s
  double effort = 50.0;   ///< N m
};

/// Which part of the URDF forms the controlled chain, and where the tool centre point is.
struct ChainSpec {
  std::string base_link;  ///< "" = the URDF's root link
  std::string tip_link;   ///< required: the last link of the chain (e.g. the hand)
  Eigen::Isometry3d tip_to_tcp = Eigen::Isometry3d::Identity();     ///< tool centre point offset
  Eigen::Isometry3d world_to_base = Eigen::Isometry3d::Identity();  ///< where the base stands
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};                         ///< world frame
};

/// The model at one joint state, everything the controller needs, each computed once.
struct ArmDynamics {
  Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();  ///< world pose of the TCP
  TaskJacobian jacobian;                                  ///< geometric, at the TCP, world frame
  Vector6 jdot_qdot = Vector6::Zero();                    ///< dJ/dt qd at the TCP, world frame
  JointMatrix mass;                                       ///< joint-space inertia M(q), kg m^2
  JointVector bias;                                       ///< C(q, qd) qd + g(q), N m
};

/// Kinematic/dynamic model of one arm. Copies share one immutable description; the queries
/// below share one set of solvers behind a lock, so copies may be used from any thread. The
/// 1 kHz path uses its own Evaluator instead.
class RobotModel {
 public:
  /// Checks the URDF text with the one URDF validator (narrate/urdf/validator.hpp: the same
  /// message, file and line as the simulator's loader gives), then builds the chain from
  /// `spec`; throws InputError naming what is wrong (a malformed file, a bad mass or inertia, a
  /// missing limit or mesh, a tip link that is absent or not below the base, a controlled joint
  /// without effort and velocity limits, ...).
  static RobotModel from_urdf(const std::string& urdf_xml, const ChainSpec& spec,
                              const UrdfOrigin& origin);
  /// The same with `source` naming the text in messages; meshes resolve against the working
  /// directory.
  static RobotModel from_urdf(const std::string& urdf_xml, const ChainSpec& spec,
                              const std::string& source = "urdf");
  /// The same from a file; its meshes resolve against its directory.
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

  /// Evaluates the model without allocating or locking: KDL solvers and scratch of its own,
  /// made once. One per thread (each TrajectoryTracker owns one).
  class Evaluator {
   public:
    explicit Evaluator(const RobotModel& model);
    ~Evaluator();
    Evaluator(Evaluator&&) noexcept;
    Evaluator& operator=(Evaluator&&) noexcept;

    /// Kinematics (TCP pose, Jacobian, dJ/dt qd: one pass over the chain) and dynamics (M, and
    /// C qd + g in one recursive Newton-Euler pass) at (q, qd), both of size dof().
    void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q,
                  const Eigen::Ref<const Eigen::VectorXd>& qd, ArmDynamics& out);
    /// g(q) alone.
    void gravity(const Eigen::Ref<const Eigen::VectorXd>& q, JointVector& out);

   private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
  };

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace narrate::tracker
