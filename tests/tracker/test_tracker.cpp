// The robot model against finite differences and bad URDFs; the Cartesian impedance controller
// in closed loop with the model's own forward dynamics (1 kHz, semi-implicit Euler): poses
// reached, pushes rejected, stale plans held, limits enforced, no NaN ever out.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "common/bad_urdfs.hpp"
#include "common/finite_difference.hpp"
#include "common/panda_model.hpp"
#include "narrate/core/error.hpp"
#include "narrate/sim/robot_description.hpp"
#include "narrate/tracker/gripper.hpp"
#include "narrate/tracker/trajectory_tracker.hpp"
#include "tracker/line_plan.hpp"
#include "tracker/reference_controller.hpp"

namespace narrate::tracker {
namespace {

using ::testing::HasSubstr;
using testing::line_plan;

const std::string& kPanda = narrate::testing::kPandaUrdf;
ChainSpec panda_spec() { return narrate::testing::panda_chain(); }
Eigen::VectorXd home() { return narrate::testing::panda_ready(); }

TEST(RobotModel, LoadsThePandaChain) {
  const RobotModel m = RobotModel::from_urdf_file(kPanda, panda_spec());
  EXPECT_EQ(m.dof(), 7);
  EXPECT_EQ(m.joint_names().front(), "panda_joint1");
  EXPECT_NEAR(m.limits()[3].upper, -0.0698, 1e-9);
  EXPECT_NEAR(m.limits()[0].effort, 87.0, 1e-9);
  const Eigen::Isometry3d tcp = m.forward(home());
  // The well-known home pose: the gripper about 0.3 m in front of the base, pointing down.
  EXPECT_NEAR(tcp.translation().x(), 0.307, 0.01);
  EXPECT_NEAR(tcp.translation().y(), 0.0, 1e-6);
  EXPECT_NEAR(tcp.translation().z(), 0.487, 0.01);
  EXPECT_NEAR((tcp.linear() * Eigen::Vector3d::UnitZ()).z(), -1.0, 1e-3);
}

TEST(RobotModel, JacobianAndBiasAccelerationMatchFiniteDifferences) {
  const RobotModel m = RobotModel::from_urdf_file(kPanda, panda_spec());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q = home(), qd(7);
    for (int i = 0; i < 7; ++i) {
      q[i] += u(rng);
      qd[i] = 2 * u(rng);
    }
    // The TCP's position and its rotation away from the pose at q (a rotation vector): their
    // derivatives at q are the Jacobian's rows.
    const Eigen::Isometry3d at_q = m.forward(q);
    const narrate::testing::VectorFunction motion = [&](const Eigen::VectorXd& x) {
      const Eigen::Isometry3d p = m.forward(x);
      const Eigen::AngleAxisd turn(p.linear() * at_q.linear().transpose());
      Eigen::VectorXd out(6);
      out << p.translation(), turn.angle() * turn.axis();
      return out;
    };
    EXPECT_LT((m.jacobian(q) - narrate::testing::central_jacobian(motion, q)).cwiseAbs().maxCoeff(),
              1e-6);
    // d/dt (J qd) along q(t) = q + t qd, at constant qd, equals Jdot qd.
    const narrate::testing::VectorFunction twist = [&](const Eigen::VectorXd& x) {
      return Eigen::VectorXd(m.jacobian(x) * qd);
    };
    EXPECT_LT(
        (m.jacobian_dot_qdot(q, qd) - narrate::testing::central_directional(twist, q, qd)).norm(),
        1e-5);
    const Eigen::MatrixXd M = m.mass_matrix(q);
    EXPECT_LT((M - M.transpose()).norm(), 1e-12);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff(), 0.0);
    // Gravity compensation holds the arm still.
    EXPECT_LT(m.forward_dynamics(q, Eigen::VectorXd::Zero(7), m.gravity(q)).norm(), 1e-9);
  }
}

std::string urdf_error(const std::string& xml, const ChainSpec& spec) {
  try {
    RobotModel::from_urdf(xml, spec, "test.urdf");
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

TEST(RobotModel, RejectsChainsItCannotControlNamingTheElement) {
  const std::string panda = read_text_file(kPanda);
  ChainSpec missing = panda_spec();
  missing.tip_link = "panda_hand_tcpx";
  EXPECT_EQ(urdf_error(panda, missing), "test.urdf: tip link 'panda_hand_tcpx' is not in the URDF");
  ChainSpec no_base = panda_spec();
  no_base.base_link = "panda_link00";
  EXPECT_EQ(urdf_error(panda, no_base), "test.urdf: base link 'panda_link00' is not in the URDF");
  ChainSpec sideways = panda_spec();
  sideways.base_link = "panda_leftfinger";
  EXPECT_THAT(
      urdf_error(panda, sideways),
      ::testing::MatchesRegex("test\\.urdf:[0-9]+: link 'panda_hand_tcp' is not below base link "
                              "'panda_leftfinger'"));
  ChainSpec to_finger = panda_spec();
  to_finger.tip_link = "panda_leftfinger";  // through a finger joint with no effort limit
  const std::string strong = "velocity=\"0.05\" effort=\"70\"";
  std::string weak = panda;
  ASSERT_NE(weak.find(strong), std::string::npos);
  weak.replace(weak.find(strong), strong.size(), "velocity=\"0.05\" effort=\"0\"");
  EXPECT_THAT(urdf_error(weak, to_finger),
              ::testing::MatchesRegex("test\\.urdf:[0-9]+: joint 'panda_finger_joint1' of the arm "
                                      "chain needs velocity and effort limits > 0"));
  EXPECT_EQ(urdf_error(weak, panda_spec()), "");  // the simulator may drive such a joint
}

TEST(RobotModel, ContinuousJointsNeedLimitsToBeControlled) {
  const std::string arm =
      "<robot name='r'><link name='a'/>"
      "<link name='b'><inertial><mass value='1'/>"
      "<inertia ixx='0.01' iyy='0.01' izz='0.01' ixy='0' ixz='0' iyz='0'/></inertial></link>"
      "<joint name='spin' type='continuous'><parent link='a'/><child link='b'/>"
      "<axis xyz='0 0 1'/>LIMIT</joint></robot>";
  ChainSpec spec;
  spec.tip_link = "b";
  std::string with_limit = arm;
  with_limit.replace(with_limit.find("LIMIT"), 5, "<limit effort='5' velocity='2'/>");
  const RobotModel m = RobotModel::from_urdf(with_limit, spec, "spin.urdf");
  EXPECT_EQ(m.dof(), 1);
  EXPECT_DOUBLE_EQ(m.limits()[0].effort, 5.0);
  EXPECT_LT(m.limits()[0].lower, -1e6);  // unbounded
  std::string without = arm;
  without.replace(without.find("LIMIT"), 5, "");
  EXPECT_THAT(urdf_error(without, spec),
              HasSubstr("joint 'spin' of the arm chain has no <limit>: the tracker needs its "
                        "effort and velocity"));
}

// Every bad URDF of the shared list, written to a file, read by the tracker and by the
// simulator: one validator, so the same message with the file and the line.
TEST(RobotModel, BadUrdfsGetTheSimulatorsMessageWithFileAndLine) {
  const std::string panda = read_text_file(kPanda);
  const auto dir = std::filesystem::temp_directory_path() / "narrate_tracker_bad_urdfs";
  std::filesystem::create_directories(dir);
  for (const auto& bad : narrate::testing::bad_urdfs(panda)) {
    ASSERT_NE(bad.xml, panda) << bad.name << ": the edit no longer matches panda.urdf";
    const std::string path = (dir / (bad.name + ".urdf")).string();
    std::ofstream(path) << bad.xml;
    std::string tracker, simulator;
    try {
      RobotModel::from_urdf_file(path, panda_spec());
    } catch (const InputError& e) {
      tracker = e.what();
    }
    try {
      sim::load_urdf(path);
    } catch (const InputError& e) {
      simulator = e.what();
    }
    EXPECT_EQ(tracker, simulator) << bad.name;
    EXPECT_THAT(tracker, ::testing::StartsWith(path + ":")) << bad.name;
    EXPECT_THAT(tracker.substr(path.size()), ::testing::MatchesRegex(":[0-9]+: .*")) << bad.name;
    for (const auto& f : bad.fragments) EXPECT_THAT(tracker, HasSubstr(f)) << bad.name;
  }
  std::filesystem::remove_all(dir);
}

// Closed loop with the model's own dynamics as the plant.
struct Plant {
  const RobotModel& model;
  Eigen::VectorXd q, qd;
  void step(const Eigen::VectorXd& tau, double dt, const Eigen::VectorXd& external = {}) {
    Eigen::VectorXd t = tau;
    if (external.size()) t += external;
    const Eigen::VectorXd qdd = model.forward_dynamics(q, qd, t);
    qd += dt * qdd;
    q += dt * qd;
  }
};

TEST(TrajectoryTracker, ReachesPosesAndTracksWithinFiveMillimetres) {
  const RobotModel m = RobotModel::from_urdf_file(kPanda, panda_spec());
  TrajectoryTracker tt(m);
  Plant plant{m, home(), Eigen::VectorXd::Zero(7)};
  const std::vector<std::pair<Vec3, double>> targets = {{{0.45, 0.0, 0.30}, 0.0},
                                                        {{0.50, 0.15, 0.15}, 0.4},
                                                        {{0.40, -0.2, 0.10}, -0.5},
                                                        {{0.55, 0.05, 0.25}, 0.2}};
  double t = 0.0, sq = 0.0;
  int n = 0;
  TrackerOutput out = tt.update(t, plant.q, plant.qd);
  for (const auto& [target, yaw] : targets) {
    Vec3 planned = out.position;  // the plan starts where the arm is
    double planned_yaw = out.yaw;
    for (int replan = 0; replan < 80; ++replan) {
      const ReferencePlan plan = line_plan(t, planned, planned_yaw, target, yaw, 0.2);
      ASSERT_EQ(tt.set_plan(plan), "");
      for (int tick = 0; tick < 50; ++tick) {
        out = tt.update(t, plant.q, plant.qd);
        ASSERT_TRUE(out.torque.allFinite());
        ASSERT_FALSE(out.holding) << out.reason;
        for (int i = 0; i < 7; ++i)
          ASSERT_LE(std::fabs(out.torque[i]), m.limits()[i].effort + 1e-9);
        sq += (out.position - out.reference_position).squaredNorm();
        ++n;
        plant.step(out.torque, 0.001);
        t += 0.001;
      }
      planned = sample(plan, t).position;
      planned_yaw = sample(plan, t).yaw;
    }
    EXPECT_LT((out.position - target).norm(), 0.005) << target.transpose();
    EXPECT_NEAR(out.yaw, yaw, 0.02);
  }
  EXPECT_LT(std::sqrt(sq / n), 0.005) << "RMS tracking error";
}

TEST(TrajectoryTracker, HoldsPoseWithoutAPlanAndUnderAPush) {
  const RobotModel m = RobotModel::from_urdf_file(kPanda, panda_spec());
  TrajectoryTracker tt(m);
  Plant plant{m, home(), Eigen::VectorXd::Zero(7)};
  const Vec3 start = m.forward(plant.q).translation();
  double t = 0.0, worst = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const TrackerOutput out = tt.update(t, plant.q, plant.qd);
    EXPECT_TRUE(out.holding);
    // A 15 N shove sideways at the hand between 0.5 s and 0.7 s.
    Eigen::VectorXd ext;
    if (t > 0.5 && t < 0.7) {
      Eigen::Matrix<double, 6, 1> f = Eigen::Matrix<double, 6, 1>::Zero();
      f[1] = 15.0;
      ext = m.jacobian(plant.q).transpose() * f;
    }
    plant.step(out.torque, 0.001, ext);
    worst = std::max(worst, (m.forward(plant.q).translation() - start).norm());
    t += 0.001;
  }
  EXPECT_LT(worst, 0.03);                                               // compliant, but bounded
  EXPECT_LT((m.forward(plant.q).translation() - start).norm(), 0.002);  // and back
}

TEST(TrajectoryTracker, StalePlanMakesTheArmHold) {
  const RobotModel m = RobotModel::from_urdf_file(kPanda, panda_spec());
  TrajectoryTracker tt(m);
  Plant plant{m, home(), Eigen::VectorXd::Zero(7)};
  const Vec3 start = m.forward(plant.q).translation();
  ASSERT_EQ(tt.set_plan(line_plan(0.0, start, tt.update(0, plant.q, plant.qd).yaw,
                                  start + Vec3(0.3, 0, 0), 0.0, 0.2)),
            "");
  double t = 0.0;
  TrackerOutput out;
  for (int k = 0; k < 1500; ++k) {  // the plan is never renewed
    out = tt.update(t, plant.q, plant.qd);
    plant.step(out.torque, 0.001);
    t += 0.001;
  }
  EXPECT_TRUE(out.holding);
  EXPECT_THAT(out.reason, HasSubstr("stale plan"));
  const Vec3 held = m.forward(plant.q).translation();
  for (int k = 0; k < 500; ++k) {
    out = tt.update(t, plant.q, plant.qd);
    plant.step(out.torque, 0.001);
    t += 0.001;
  }
  EXPECT_LT((m.forward(plant.q).translation() - held).norm(), 0.005);
  EXPECT_LT((held - start).norm(), 0.3 * 0.25 + 0.02);  // it stopped within the timeout
}

TEST(TrajectoryTracker, RejectsNonFiniteInputAndNeverOutputsNaN) {
  const RobotModel m = RobotModel::from_urdf_file(kPanda, panda_spec());
  TrajectoryTracker tt(m);
  const Eigen::VectorXd q = home(), qd = Eigen::VectorXd::Zero(7);
  tt.update(0.0, q, qd);
  Eigen::VectorXd bad = q;
  bad[2] = std::nan("");
  const TrackerOutput out = tt.update(0.001, bad, qd);
  EXPECT_TRUE(out.holding);
  EXPECT_THAT(out.reason, HasSubstr("invalid joint state"));
  EXPECT_TRUE(out.torque.allFinite());
  EXPECT_LT((out.torque - m.gravity(q)).norm(), 1e-6);
  EXPECT_TRUE(tt.update(0.002, Eigen::VectorXd::Zero(3), qd).holding);  // wrong size
  ReferencePlan nan_plan = line_plan(0.0, {0.4, 0, 0.3}, 0, {0.5, 0, 0.3}, 0, 0.1);
  nan_plan.positions[3].x() = INFINITY;
  EXPECT_THAT(tt.set_plan(nan_plan), HasSubstr("positions[3] is not finite"));
  ReferencePlan short_plan;
  short_plan.positions = {{0.4, 0, 0.3}};
  short_plan.yaws = {0};
  EXPECT_THAT(tt.set_plan(short_plan), HasSubstr("at least 2 points"));
}

TEST(TrajectoryTracker, TorqueRateAndSingularities) {
  const RobotModel m = RobotModel::from_urdf_file(kPanda, panda_spec());
  TrajectoryTracker tt(m);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);  // stretched straight up: singular
  q[3] = -0.003;
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(7);
  ASSERT_LT(testing::smallest_lambda_inverse_eigenvalue(m, q), tt.config().singular_value_floor);
  Eigen::VectorXd prev = tt.update(0.0, q, qd).torque;
  // A far target demands large forces: the output stays finite, bounded and rate-limited.
  ASSERT_EQ(tt.set_plan(line_plan(0.0, {0.6, 0.3, 0.1}, 1.0, {0.6, 0.3, 0.1}, 1.0, 0.2)), "");
  for (int k = 1; k < 200; ++k) {
    const Eigen::VectorXd tau = tt.update(0.001 * k, q, qd).torque;
    ASSERT_TRUE(tau.allFinite());
    EXPECT_LE((tau - prev).cwiseAbs().maxCoeff(), 1000.0 * 0.001 + 1e-9);
    prev = tau;
  }
}

TEST(TrajectoryTracker, AJumpOfTheReferenceIsApproachedWithoutDiverging) {
  const RobotModel m = RobotModel::from_urdf_file(kPanda, panda_spec());
  TrajectoryTracker tt(m);
  Plant plant{m, home(), Eigen::VectorXd::Zero(7)};
  const Vec3 target = m.forward(plant.q).translation() + Vec3(0.15, 0.2, -0.25);  // 36 cm away
  ReferencePlan plan;
  plan.positions.assign(2, target);
  plan.yaws.assign(2, 0.3);
  double t = 0.0, farthest = 0.0;
  TrackerOutput out;
  for (int k = 0; k < 4000; ++k) {
    if (k % 50 == 0) {
      plan.t0 = t;
      ASSERT_EQ(tt.set_plan(plan), "");
    }
    out = tt.update(t, plant.q, plant.qd);
    ASSERT_TRUE(out.torque.allFinite());
    farthest = std::max(farthest, (out.position - target).norm());
    plant.step(out.torque, 0.001);
    t += 0.001;
  }
  EXPECT_LT(farthest, 0.40);  // never moved away first
  EXPECT_LT((out.position - target).norm(), 0.005);
  EXPECT_NEAR(out.yaw, 0.3, 0.02);
}

// The torques of one update from a fresh tracker (no rate limit) against the textbook formula
// (M^-1 by inverse(), Lambda by eigen-decomposition, the null-space projector as a matrix).
// Returns the relative error; `clamped` counts the joints at their effort limit (compared there
// after the same clamp).
double torque_error_against_reference(const RobotModel& m, const Eigen::VectorXd& q,
                                      const Eigen::VectorXd& qd, const Vec3& offset, int& clamped) {
  TrackerConfig config;
  config.torque_rate_limit = 1e12;  // compare the control law, not the rate limit
  TrajectoryTracker tt(m, config);
  const Vec3 x = m.forward(q).translation();
  const ReferencePlan plan = line_plan(0.0, x + offset, 0.1, x + 3 * offset, -0.2, 0.1);
  if (!tt.set_plan(plan).empty()) return INFINITY;
  const double t = 0.012;
  const Eigen::VectorXd tau = tt.update(t, q, qd).torque;
  Eigen::VectorXd expected = testing::reference_torque(m, tt.config(), sample(plan, t), q, qd);
  for (int i = 0; i < m.dof(); ++i) {
    const double effort = m.limits()[i].effort;
    if (std::fabs(expected[i]) >= effort) ++clamped;
    expected[i] = std::clamp(expected[i], -effort, effort);
  }
  return (tau - expected).norm() / expected.norm();
}

TEST(TrajectoryTracker, TorquesMatchTheTextbookFormulaAwayFromSingularities) {
  const RobotModel m = RobotModel::from_urdf_file(kPanda, panda_spec());
  const double floor = TrackerConfig{}.singular_value_floor;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int clamped = 0;
  const int samples = 200;
  for (int k = 0; k < samples; ++k) {
    Eigen::VectorXd q = home(), qd(7);
    for (int i = 0; i < 7; ++i) {
      q[i] += 0.6 * u(rng);
      qd[i] = 0.5 * u(rng);
    }
    q[3] = std::min(q[3], -0.3);  // keep the elbow bent
    // Premise: away from singularities, Lambda is the exact inverse (no damping).
    ASSERT_GT(testing::smallest_lambda_inverse_eigenvalue(m, q), 2.0 * floor) << q.transpose();
    const Vec3 offset(0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng));
    EXPECT_LT(torque_error_against_reference(m, q, qd, offset, clamped), 1e-9) << q.transpose();
  }
  EXPECT_LT(clamped, samples * 7 / 10);  // premise: most joints compared unclamped
}

TEST(TrajectoryTracker, TorquesMatchTheTextbookFormulaNearSingularities) {
  const RobotModel m = RobotModel::from_urdf_file(kPanda, panda_spec());
  const double floor = TrackerConfig{}.singular_value_floor;
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int clamped = 0, damped = 0;
  for (int k = 0; k < 50; ++k) {
    // Stretched straight up, the elbow within 5 mrad of straight (past its joint limit: only
    // there is an eigenvalue of Lambda^-1 below the floor).
    Eigen::VectorXd q = Eigen::VectorXd::Zero(7), qd(7);
    for (int i = 0; i < 7; ++i) {
      q[i] = 0.01 * u(rng);
      qd[i] = 0.2 * u(rng);
    }
    q[3] = -0.0025 * (1.0 + u(rng));
    damped += testing::smallest_lambda_inverse_eigenvalue(m, q) < floor;
    EXPECT_LT(torque_error_against_reference(m, q, qd, Vec3(0.01, 0, 0), clamped), 1e-9)
        << q.transpose();
  }
  EXPECT_EQ(damped, 50);  // premise: every state used the damped inverse
}

TEST(GripperMonitor, DetectsAGraspFromTheFingerWidth) {
  GripperMonitor g;
  const GripperCommand close = g.command(GripperAction::Close);
  EXPECT_EQ(close.width, 0.0);
  EXPECT_GT(close.max_force, 0.0);
  double t = 0.0, w = 0.08;
  for (int k = 0; k < 600; ++k, t += 0.001) {
    w = std::max(0.04, w - 0.1 * 0.001);  // closes at 0.1 m/s until blocked by a 4 cm cube
    g.update(t, w);
  }
  EXPECT_EQ(g.state(), GraspState::Holding);
  g.command(GripperAction::Close);
  for (int k = 0; k < 900; ++k, t += 0.001) {
    w = std::max(0.0, w - 0.1 * 0.001);  // nothing in between: closes fully
    g.update(t, w);
  }
  EXPECT_EQ(g.state(), GraspState::Empty);
  EXPECT_EQ(g.command(GripperAction::Open).width, 0.08);
  EXPECT_EQ(g.update(t, std::nan("")), GraspState::Unknown);
}

}  // namespace
}  // namespace narrate::tracker
