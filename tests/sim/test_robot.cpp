// Robot descriptions and the arm in the physics world: URDF loading and its errors, kinematics
// against Bullet, gravity compensation, torque commands and their refusal.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "common/bad_urdfs.hpp"
#include "common/finite_difference.hpp"
#include "helpers.hpp"
#include "narrate/core/error.hpp"
#include "narrate/sim/robot_description.hpp"
#include "narrate/sim/scenes.hpp"
#include "narrate/sim/world.hpp"

namespace narrate::sim {
namespace {

using ::testing::HasSubstr;
using testing::JointPd;

std::string panda_text() { return read_text_file(robots_dir() + "/panda.urdf"); }

// Whether parse_urdf (source "bad.urdf") throws an InputError whose message contains every
// fragment; the caller asserts it.
::testing::AssertionResult rejected_with(const std::string& xml,
                                         const std::vector<std::string>& fragments,
                                         const std::string& base_dir = robots_dir()) {
  try {
    parse_urdf(xml, base_dir, "bad.urdf");
  } catch (const InputError& e) {
    const std::string m = e.what();
    for (const auto& f : fragments)
      if (m.find(f) == std::string::npos)
        return ::testing::AssertionFailure() << "'" << m << "' lacks '" << f << "'";
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "accepted a bad URDF; expected " << fragments.front();
}

World panda_world(const std::vector<double>& q0 = {}) {
  World w;
  w.add_robot("panda", panda_spec(), Pose{}, q0);
  return w;
}

TEST(PandaUrdf, LoadsWithPublishedLimitsAndMasses) {
  const RobotSpec spec = panda_spec();
  const RobotDescription& d = spec.description;
  EXPECT_EQ(d.name, "panda");
  ASSERT_EQ(d.movable_joints().size(), 9u);
  const double tau_max[] = {87, 87, 87, 87, 12, 12, 12};
  const double dq_max[] = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
  for (int k = 0; k < 7; ++k) {
    const Joint& j = d.joints[d.joint_index("panda_joint" + std::to_string(k + 1))];
    EXPECT_EQ(j.type, JointType::Revolute);
    EXPECT_DOUBLE_EQ(j.limits.effort, tau_max[k]);
    EXPECT_DOUBLE_EQ(j.limits.velocity, dq_max[k]);
  }
  const Joint& j4 = d.joints[d.joint_index("panda_joint4")];
  EXPECT_DOUBLE_EQ(j4.limits.lower, -3.0718);
  EXPECT_DOUBLE_EQ(j4.limits.upper, -0.0698);
  double mass = 0.0;
  for (const auto& l : d.links)
    if (l.inertial) mass += l.inertial->mass;
  EXPECT_NEAR(mass, 17.41, 0.05);  // links 0-7 + hand + fingers
  const Joint& f = d.joints[d.joint_index("panda_finger_joint1")];
  EXPECT_EQ(f.type, JointType::Prismatic);
  EXPECT_DOUBLE_EQ(f.limits.upper, 0.04);  // 0.08 m stroke over two fingers
  for (const auto& l : d.links) {
    if (l.name.find("link") != std::string::npos && l.name != "panda_link8") {
      EXPECT_FALSE(l.collisions.empty()) << l.name;
    }
  }
}

TEST(RobotModels, AreTheShippedUrdfsByNameAndAnUnknownNameSaysWhichThereAre) {
  EXPECT_EQ(robot_names(), (std::vector<std::string>{"panda", "ur5e"}));
  const RobotSpec panda = robot_spec("panda");
  EXPECT_EQ(panda.tcp_link, panda_spec().tcp_link);
  EXPECT_EQ(panda.home, panda_spec().home);
  const RobotSpec ur5e = robot_spec("ur5e");
  EXPECT_EQ(ur5e.description.movable_joints().size(), 8u) << "6 arm joints and 2 fingers";
  EXPECT_EQ(ur5e.finger_joints.size(), 2u);
  EXPECT_EQ(ur5e.tcp_link, "gripper_tcp");
  EXPECT_NE(ur5e.urdf.find("flange_to_gripper_base"), std::string::npos);
  EXPECT_THAT([] { robot_spec("kuka"); },
              ::testing::ThrowsMessage<InputError>(::testing::AllOf(
                  ::testing::HasSubstr("\"kuka\""), ::testing::HasSubstr("(panda, ur5e)"))));
}

TEST(PandaUrdf, ReadyPoseHasTheHandPointingDownInFrontOfTheBase) {
  World w = panda_world();
  const Pose tcp = w.tcp_pose("panda");
  // Franka's ready posture: flange 0.307 m ahead, 0.59 m up; the TCP 0.1034 m below it.
  EXPECT_NEAR(tcp.position.x(), 0.307, 2e-3);
  EXPECT_NEAR(tcp.position.y(), 0.0, 1e-6);
  EXPECT_NEAR(tcp.position.z(), 0.590 - 0.1034, 3e-3);
  EXPECT_NEAR((tcp.orientation * Vec3::UnitZ()).z(), -1.0, 1e-6);
  EXPECT_NEAR(w.gripper("panda").width, 0.08, 1e-9);
  // The fingers close along world y at the ready posture.
  const Vec3 left = w.link_pose("panda", "panda_leftfinger").position;
  const Vec3 right = w.link_pose("panda", "panda_rightfinger").position;
  EXPECT_NEAR(std::abs((left - right).y()), 0.08, 1e-6);
}

// The second embodiment at home: the gripper pointing down in front of the base with its
// fingers closing along world y, as the Panda's at its ready posture, so the planner's yaw and
// the scenes mean the same for both.
TEST(Ur5eUrdf, HomeHasTheGripperPointingDownInFrontOfTheBase) {
  World w;
  const RobotSpec spec = robot_spec("ur5e");
  w.add_robot("ur5e", spec, Pose{}, spec.home);
  const Pose tcp = w.tcp_pose("ur5e");
  EXPECT_GT(tcp.position.x(), 0.25);
  EXPECT_NEAR(tcp.position.y(), 0.0, 0.15);
  EXPECT_GT(tcp.position.z(), 0.2);
  EXPECT_NEAR((tcp.orientation * Vec3::UnitZ()).z(), -1.0, 1e-6);
  EXPECT_NEAR((tcp.orientation * Vec3::UnitX()).x(), 1.0, 1e-6) << "yaw 0, as the Panda's";
  EXPECT_NEAR(w.gripper("ur5e").width, 0.085, 1e-9);
  const Vec3 left = w.link_pose("ur5e", "gripper_leftfinger").position;
  const Vec3 right = w.link_pose("ur5e", "gripper_rightfinger").position;
  EXPECT_NEAR(std::abs((left - right).y()), 0.085, 1e-6);
  EXPECT_NEAR((left - right).x(), 0.0, 1e-6);
}

TEST(Ur5eUrdf, ATaskSceneTakesTheArmModelByName) {
  const SceneSpec one = make_scene(Task::Stack, 1, "ur5e");
  ASSERT_EQ(one.robots.size(), 1u);
  EXPECT_EQ(one.robots[0].name, "ur5e");
  EXPECT_EQ(one.robots[0].spec.tcp_link, "gripper_tcp");
  EXPECT_EQ(one.robots[0].base.position, make_scene(Task::Stack, 1).robots[0].base.position);
  const SceneSpec two = make_scene(Task::CookSteak, 1, "ur5e");
  ASSERT_EQ(two.robots.size(), 2u);
  EXPECT_EQ(two.robots[1].name, "right");
  EXPECT_EQ(two.robots[1].q0, robot_spec("ur5e").home);
  EXPECT_THROW(make_scene(Task::Stack, 1, "kuka"), InputError);
}

TEST(PandaWorld, BulletKinematicsMatchTheDescription) {
  World w = panda_world();
  const RobotSpec& spec = w.robot_spec("panda");
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<double> q;
    for (int j = 1; j <= 7; ++j) {
      const auto& lim =
          spec.description.joints[spec.description.joint_index("panda_joint" + std::to_string(j))]
              .limits;
      q.push_back(std::uniform_real_distribution<double>(lim.lower, lim.upper)(rng));
    }
    w.set_joint_positions("panda", q);
    for (const char* link :
         {"panda_link3", "panda_link7", "panda_hand", "panda_hand_tcp", "panda_leftfinger"}) {
      const int l = spec.description.link_index(link);
      const Pose expected = spec.description.link_pose(l, testing::full_q(spec, q));
      const Pose got = w.link_pose("panda", link);
      EXPECT_LT((got.position - expected.position).norm(), 1e-9) << link;
      EXPECT_LT(got.orientation.angularDistance(expected.orientation), 1e-9) << link;
    }
  }
}

TEST(PandaWorld, JacobianMatchesFiniteDifferences) {
  World w = panda_world();
  const std::vector<double> q = {0.3, -0.5, 0.2, -2.0, 0.4, 1.8, 0.1};
  w.set_joint_positions("panda", q);
  const Eigen::MatrixXd J = w.jacobian("panda", "panda_hand_tcp");
  const Pose at_q = w.tcp_pose("panda");
  // The TCP's position and its rotation away from the pose at q (a rotation vector), from
  // Bullet: their derivatives at q are the Jacobian's rows.
  const narrate::testing::VectorFunction motion = [&](const Eigen::VectorXd& x) {
    w.set_joint_positions("panda", std::vector<double>(x.data(), x.data() + x.size()));
    const Pose p = w.tcp_pose("panda");
    const Eigen::AngleAxisd turn(p.orientation * at_q.orientation.conjugate());
    Eigen::VectorXd out(6);
    out << p.position, turn.angle() * turn.axis();
    return out;
  };
  const Eigen::MatrixXd fd = narrate::testing::central_jacobian(
      motion, Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size())));
  ASSERT_EQ(J.cols(), fd.cols());
  EXPECT_LT((J - fd).cwiseAbs().maxCoeff(), 1e-7);
}

TEST(PandaWorld, GravityCompensationHoldsAnyPosture) {
  for (const auto& q0 : std::vector<std::vector<double>>{{0, -0.785, 0, -2.356, 0, 1.571, 0.785},
                                                         {0.5, 0.3, -0.4, -1.2, 0.8, 2.5, -0.6}}) {
    World w = panda_world(q0);
    for (int i = 0; i < 2000; ++i) {
      ASSERT_TRUE(w.set_joint_torques("panda", w.gravity_torques("panda")).accepted);
      w.step();
    }
    const JointState s = w.joint_state("panda");
    for (int k = 0; k < 7; ++k) {
      EXPECT_NEAR(s.position[k], q0[k], 2e-3) << "joint " << k + 1;
      EXPECT_NEAR(s.velocity[k], 0.0, 2e-3);
    }
  }
}

TEST(PandaWorld, WithoutTorquesTheArmFalls) {
  World w = panda_world();
  const auto q0 = w.joint_state("panda").position;
  w.step(500);
  const auto q = w.joint_state("panda").position;
  EXPECT_GT(std::abs(q[1] - q0[1]) + std::abs(q[3] - q0[3]), 0.05);
}

TEST(PandaWorld, PdReachesAJointTarget) {
  World w = panda_world();
  const std::vector<double> goal = {0.4, -0.2, -0.3, -1.9, 0.3, 1.9, 1.2};
  testing::move_joints(w, "panda", goal, 1.5, JointPd::panda(), 0.5);
  const auto q = w.joint_state("panda").position;
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(q[k], goal[k], 0.01) << "joint " << k + 1;
}

TEST(PandaWorld, NanTorqueIsRefusedAndTheArmHeld) {
  World w = panda_world();
  w.step(10);
  const auto q0 = w.joint_state("panda").position;
  std::vector<double> tau = w.gravity_torques("panda");
  tau[3] = std::numeric_limits<double>::quiet_NaN();
  const CommandStatus s = w.set_joint_torques("panda", tau);
  EXPECT_FALSE(s.accepted);
  EXPECT_THAT(s.message, HasSubstr("panda_joint4"));
  EXPECT_EQ(w.control_mode("panda"), ControlMode::Hold);
  w.step(1000);
  const JointState js = w.joint_state("panda");
  for (int k = 0; k < 7; ++k) {
    EXPECT_NEAR(js.position[k], q0[k], 2e-3) << "joint " << k + 1;
    EXPECT_TRUE(std::isfinite(js.torque[k]));
  }
  // Infinity and a wrong size are refused too; a good command takes over again.
  tau[3] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(w.set_joint_torques("panda", tau).accepted);
  EXPECT_FALSE(w.set_joint_torques("panda", std::vector<double>(6, 0.0)).accepted);
  EXPECT_TRUE(w.set_joint_torques("panda", w.gravity_torques("panda")).accepted);
  EXPECT_EQ(w.control_mode("panda"), ControlMode::Torque);
}

TEST(PandaWorld, TorquesBeyondTheLimitsAreClamped) {
  World w = panda_world();
  std::vector<double> tau(7, 500.0);
  const CommandStatus s = w.set_joint_torques("panda", tau);
  EXPECT_TRUE(s.accepted);
  EXPECT_TRUE(s.clamped);
  w.step();
  const JointState js = w.joint_state("panda");
  EXPECT_DOUBLE_EQ(js.torque[0], 87.0);
  EXPECT_DOUBLE_EQ(js.torque[6], 12.0);
}

TEST(PandaWorld, BadGripperCommandsAreRefused) {
  World w = panda_world();
  EXPECT_FALSE(w.set_gripper("panda", {std::nan(""), 20}).accepted);
  EXPECT_FALSE(w.set_gripper("panda", {0.02, -1}).accepted);
  EXPECT_TRUE(w.set_gripper("panda", {0.2, 20}).clamped);
  EXPECT_DOUBLE_EQ(w.gripper("panda").command.width, 0.08);
  EXPECT_THROW(w.set_gripper("nobody", {0.02, 20}), InputError);
}

TEST(PandaWorld, GripperClosesAndOpensAtItsSpeed) {
  World w = panda_world();
  w.hold("panda");
  w.set_gripper("panda", {0.0, 20.0});
  w.step(400);  // 0.4 s at 0.05 m/s per finger: 0.04 m closed of the 0.08
  EXPECT_NEAR(w.gripper("panda").width, 0.04, 0.004);
  w.step(600);
  EXPECT_NEAR(w.gripper("panda").width, 0.0, 1e-3);
  w.set_gripper("panda", {0.05, 20.0});
  w.step(1000);
  EXPECT_NEAR(w.gripper("panda").width, 0.05, 1e-3);
}

TEST(Determinism, SameCommandsGiveBitIdenticalTrajectories) {
  auto run = [] {
    World w = panda_world();
    const JointPd pd = JointPd::panda();
    const std::vector<double> goal = {0.3, 0.1, -0.2, -1.8, 0.2, 1.9, 0.5};
    testing::move_joints(w, "panda", goal, 0.5, pd, 0.1);
    return w.joint_state("panda");
  };
  const JointState a = run(), b = run();
  for (int k = 0; k < 7; ++k) {
    EXPECT_EQ(a.position[k], b.position[k]);
    EXPECT_EQ(a.velocity[k], b.velocity[k]);
  }
}

// ---- bad descriptions ----------------------------------------------------------------------

TEST(UrdfErrors, OtherMistakesAreNamed) {
  EXPECT_TRUE(rejected_with("<robot name='r'><link name='a'/></robot", {"not well-formed"}));
  EXPECT_TRUE(
      rejected_with("<robot name='r'><link name='a'/><link name='b'/>"
                    "<joint name='j' type='floating'><parent link='a'/><child link='b'/></joint>"
                    "</robot>",
                    {"joint 'j'", "floating", "not supported"}));
  EXPECT_TRUE(
      rejected_with("<robot name='r'><link name='a'/><link name='b'/>"
                    "<joint name='j' type='revolute'><parent link='a'/><child link='b'/></joint>"
                    "</robot>",
                    {"joint 'j'", "<limit>"}));
  EXPECT_TRUE(
      rejected_with("<robot name='r'><link name='a'><inertial><mass value='1'/>"
                    "<inertia ixx='1' iyy='1' izz='5' ixy='0' ixz='0' iyz='0'/></inertial></link>"
                    "</robot>",
                    {"link 'a'", "not physical"}));
  EXPECT_TRUE(
      rejected_with("<robot name='r'><link name='a'><visual><geometry><box size='1 x 1'/>"
                    "</geometry></visual></link></robot>",
                    {"link 'a' visual[0]", "'x'"}));
}

// The shared list of bad Panda URDFs (the tracker's model gets the same messages: see
// tests/tracker): each named by the one validator with the file and the line.
TEST(UrdfErrors, SharedBadUrdfsAreNamedWithTheLine) {
  const std::string panda = panda_text();
  for (const auto& bad : narrate::testing::bad_urdfs(panda)) {
    ASSERT_NE(bad.xml, panda) << bad.name << ": the edit no longer matches panda.urdf";
    std::vector<std::string> expected = bad.fragments;
    expected.push_back("bad.urdf:");
    EXPECT_TRUE(rejected_with(bad.xml, expected));
  }
}

TEST(UrdfErrors, UnsupportedMeshFormatNamesTheFileLineAndLink) {
  const auto dir = std::filesystem::temp_directory_path() / "narrate_sim_dae_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bob.dae") << "<COLLADA/>";
  const std::string xml =
      "<robot name='pendulum'>\n<link name='base'/>\n"
      "<link name='bob'><visual><geometry><mesh filename='bob.dae'/></geometry></visual></link>\n"
      "<joint name='swing' type='continuous'><parent link='base'/><child link='bob'/></joint>"
      "</robot>";
  EXPECT_TRUE(rejected_with(xml, {"bad.urdf:3: link 'bob' visual[0]", "format '.dae'", "only STL"},
                            dir.string()));
  std::filesystem::remove_all(dir);
}

TEST(UrdfErrors, MasslessMovingLinkIsRejectedByTheWorld) {
  const RobotDescription d = parse_urdf(
      "<robot name='r'><link name='a'/><link name='b'/>"
      "<joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
      "<limit lower='0' upper='1' effort='1' velocity='1'/></joint></robot>",
      ".", "r.urdf");
  World w;
  try {
    w.add_robot("r", generic_spec(d), Pose{});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("link 'b' is moved by joint 'j'"));
  }
  // A refused robot leaves nothing behind; the world goes on.
  EXPECT_TRUE(w.robot_names().empty());
  EXPECT_THROW(w.add_robot("panda", panda_spec(), Pose{}, {0.0, 0.1}), InputError);
  EXPECT_TRUE(w.robot_names().empty());
  w.add_robot("panda", panda_spec(), Pose{});
  EXPECT_THROW(w.add_robot("panda", panda_spec(), Pose{}), InputError);  // the name is taken
  w.step(10);
  EXPECT_EQ(w.robot_names().size(), 1u);
}

TEST(UrdfErrors, MissingFileIsNamed) {
  try {
    load_urdf("/nonexistent/robot.urdf");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/robot.urdf"));
  }
}

// ---- other arms --------------------------------------------------------------------------------

TEST(OtherArm, Ur5eLoadsAndHoldsUnderGravityCompensation) {
  RobotSpec spec = generic_spec(load_urdf(robots_dir() + "/ur5e.urdf"));
  EXPECT_TRUE(spec.finger_joints.empty());
  EXPECT_EQ(spec.tcp_link, "flange");
  ASSERT_EQ(spec.home.size(), 6u);
  World w;
  const std::vector<double> q0 = {0.2, -1.2, 1.4, -1.6, -1.57, 0.3};
  w.add_robot("ur", spec, Pose{Vec3(0, 0, 0), Quat::Identity()}, q0);
  EXPECT_EQ(w.arm_joint_names("ur").size(), 6u);
  EXPECT_FALSE(w.gripper("ur").present);
  // Physics and description agree on the flange, 0.1 m from the wrist.
  const Pose flange = w.tcp_pose("ur");
  const Pose expected = testing::tcp_at(w, "ur", q0);
  EXPECT_LT((flange.position - expected.position).norm(), 1e-9);
  for (int i = 0; i < 1500; ++i) {
    w.set_joint_torques("ur", w.gravity_torques("ur"));
    w.step();
  }
  const auto q = w.joint_state("ur").position;
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(q[k], q0[k], 2e-3) << "joint " << k;
  // And a PD moves it.
  const std::vector<double> goal = {-0.4, -1.0, 1.0, -1.2, -1.2, 1.0};
  testing::move_joints(w, "ur", goal, 1.0,
                       JointPd{{400, 400, 300, 30, 30, 5}, {30, 30, 20, 2, 2, 0.3}}, 0.5);
  const auto q2 = w.joint_state("ur").position;
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(q2[k], goal[k], 0.02) << "joint " << k;
}

TEST(OtherArm, StlMeshLinksLoadAndCollide) {
  const auto dir = std::filesystem::temp_directory_path() / "narrate_sim_stl_test";
  std::filesystem::create_directories(dir / "meshes");
  {
    // An ASCII STL of a 0.1 m cube centred on the origin.
    std::ofstream stl(dir / "meshes" / "cube.stl");
    stl << "solid cube\n";
    const double h = 0.05;
    const Vec3 c[8] = {{-h, -h, -h}, {h, -h, -h}, {h, h, -h}, {-h, h, -h},
                       {-h, -h, h},  {h, -h, h},  {h, h, h},  {-h, h, h}};
    const int f[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                          {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
    for (const auto& t : f) {
      stl << "facet normal 0 0 0\nouter loop\n";
      for (int k : t) stl << "vertex " << c[k].x() << " " << c[k].y() << " " << c[k].z() << "\n";
      stl << "endloop\nendfacet\n";
    }
    stl << "endsolid cube\n";
  }
  const std::string xml =
      "<robot name='pendulum'><link name='base'/>"
      "<link name='bob'><inertial><origin xyz='0 0 -0.3'/><mass value='1'/>"
      "<inertia ixx='0.002' iyy='0.002' izz='0.002' ixy='0' ixz='0' iyz='0'/></inertial>"
      "<visual><origin xyz='0 0 -0.3'/><geometry><mesh filename='meshes/cube.stl'/></geometry>"
      "</visual><collision><origin xyz='0 0 -0.3'/>"
      "<geometry><mesh filename='meshes/cube.stl'/></geometry></collision></link>"
      "<joint name='swing' type='continuous'><parent link='base'/><child link='bob'/>"
      "<axis xyz='1 0 0'/><limit effort='10' velocity='5'/></joint></robot>";
  const RobotDescription d = parse_urdf(xml, dir.string(), "pendulum.urdf");
  ASSERT_EQ(d.links[1].collisions.size(), 1u);
  ASSERT_TRUE(d.links[1].collisions[0].shape.mesh);
  EXPECT_NEAR(d.links[1].collisions[0].shape.volume(), 1e-3, 1e-9);
  // The mesh bob, hanging 0.3 m below the pivot, touches a box fixture placed under it.
  World w;
  w.add_robot("p", generic_spec(d), Pose{Vec3(0, 0, 0.5), Quat::Identity()}, {0.0});
  ObjectSpec block;
  block.name = "block";
  block.parts.push_back({"", Shape::box(Vec3(0.1, 0.1, 0.1)), Pose{}, {}, true});
  block.mass = 0.0;                                            // a fixture
  block.pose.position = Vec3(0, 0, 0.5 - 0.3 - 0.05 - 0.048);  // 2 mm into the bob
  w.add_object(block);
  w.step(200);
  bool touching = false;
  for (const Contact& c : w.contacts())
    touching |=
        (c.a.body == "p" && c.b.body == "block") || (c.a.body == "block" && c.b.body == "p");
  EXPECT_TRUE(touching);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace narrate::sim
