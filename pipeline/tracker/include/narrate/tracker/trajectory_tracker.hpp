#pragma once
// The Trajectory Tracker (paper eq. 10): a Cartesian impedance controller. The desired
// end-effector acceleration comes from PD on the MPC reference,
//   w* = a_ref + Kp (x* - x) + Kd (v* - v),
// and the torques are tau = J^T (Lambda w* + mu + r) with the task-space inertia Lambda,
// Coriolis mu and gravity r of the robot model; for a redundant arm the Coriolis and gravity
// compensation act in full joint space and a posture term acts in the null space. The gripper
// points down with its yaw from psi. Joint, velocity, torque and torque-rate limits are
// enforced; nothing non-finite is ever output.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>

#include "narrate/tracker/reference.hpp"
#include "narrate/tracker/robot_model.hpp"

namespace narrate::tracker {

/// Gains and limits of the controller (defaults: Franka Panda at 1 kHz).
struct TrackerConfig {
  double kp_position = 900.0;     ///< 1/s^2 (the task is decoupled by Lambda)
  double kd_position = 60.0;      ///< 1/s
  double kp_orientation = 600.0;  ///< 1/s^2
  double kd_orientation = 50.0;   ///< 1/s
  double kp_posture = 25.0;       ///< 1/s^2, null space
  double kd_posture = 10.0;       ///< 1/s
  Eigen::VectorXd rest_posture;   ///< empty: the middle of each joint's range
  /// Errors fed to the PD are clipped, so a jump of the reference (a new plan far from the arm)
  /// gives a bounded pull instead of torques that saturate and fight each other.
  double max_position_error = 0.05;       ///< m
  double max_orientation_error = 0.35;    ///< rad
  double period = 0.001;                  ///< s between updates
  double stale_timeout = 0.25;            ///< s without a new plan before the arm holds
  double torque_rate_limit = 1000.0;      ///< N m / s (Franka's published value)
  double joint_limit_margin = 0.12;       ///< rad: pushed back inside within this distance
  double joint_limit_gain = 400.0;        ///< 1/s^2 for that push
  double velocity_limit_fraction = 0.85;  ///< damp joints faster than this share of their limit
  /// Eigenvalues of Lambda^-1 (1/kg, 1/(kg m^2)) below this are damped: effective masses are
  /// capped near singularities; the Panda's are a few kg (and 0.01-0.1 kg m^2) elsewhere.
  double singular_value_floor = 1e-2;
};

/// One controller step's result.
struct TrackerOutput {
  Eigen::VectorXd torque;  ///< joint torques, always finite and within limits
  bool holding = false;    ///< true: no usable plan, the arm holds its pose
  std::string reason;      ///< why it holds ("no plan", "stale plan", "invalid joint state ...")
  Vec3 position = Vec3::Zero();            ///< measured TCP position
  Vec3 reference_position = Vec3::Zero();  ///< what it tracks
  double yaw = 0.0;
  double reference_yaw = 0.0;
};

/// Orientation of the gripper pointing down with yaw psi (at 0 its x axis is world x and the
/// fingers open along world y, as in the Panda's ready posture).
Eigen::Matrix3d gripper_down(double yaw);
/// Yaw of a gripper orientation (the MPC's psi).
double gripper_yaw(const Eigen::Matrix3d& rotation);

/// The controller for one arm. Not thread-safe. update() allocates nothing and takes no lock:
/// the model's solvers, every vector and the output are made in the constructor.
class TrajectoryTracker {
 public:
  explicit TrajectoryTracker(RobotModel model, TrackerConfig config = {});

  /// A new plan from the MPC; returns the reason when rejected (then the old one stays).
  std::string set_plan(ReferencePlan plan);
  /// Holds the current pose until the next plan.
  void hold(std::string_view reason);
  /// One control step at time t with the measured joint state. The result lives in the tracker
  /// and is overwritten by the next call.
  const TrackerOutput& update(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

  const RobotModel& model() const { return model_; }
  const TrackerConfig& config() const { return config_; }

 private:
  void task_acceleration(const CartesianReference& ref, const Vector6& twist, Vector6& wdot) const;
  bool impedance_torque(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Vector6& wdot);
  void apply_lambda(const Eigen::Matrix<double, 6, 6>& lambda_inv, const Vector6& rhs,
                    Vector6& out) const;
  void joint_safety(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  void fallback_torque();
  void limit_torque();

  RobotModel model_;
  TrackerConfig config_;
  RobotModel::Evaluator evaluator_;  // this tracker's own solvers: no lock per tick
  ArmDynamics dynamics_;
  std::optional<ReferencePlan> plan_;
  bool holding_ = true;
  std::string hold_reason_ = "no plan yet";
  std::string stale_reason_;                     // formatted once from the config
  std::optional<CartesianReference> hold_pose_;  // captured when the hold began
  JointVector last_torque_, last_q_, rest_posture_, tau_;
  bool have_valid_state_ = false;
  TrackerOutput out_;
};

}  // namespace narrate::tracker
