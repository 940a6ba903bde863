// The cell description: the simulated cell's, what the arms built from it are, the trip through
// /robot/cell's IDL sample, the cell's URDF for /robot_description, and the descriptions that
// are refused (each message names the arm and the element).

#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <narrate_msgs/CellPubSubTypes.h>

#include <random>
#include <string>

#include "cell_convert.hpp"
#include "description.hpp"
#include "narrate/core/error.hpp"
#include "narrate/runner/episode_parts.hpp"
#include "narrate/sim/robot_description.hpp"
#include "narrate/sim/scenes.hpp"
#include "narrate/tracker/robot_model.hpp"

namespace narrate {
namespace {

using episode::CellDescription;

CellDescription cell_of(sim::Task task) {
  return runner::cell_description(sim::make_scene(task, 3));
}

// Random joint positions within each joint's limits.
Eigen::VectorXd random_q(const tracker::RobotModel& m, std::mt19937& rng) {
  Eigen::VectorXd q(m.dof());
  for (int i = 0; i < m.dof(); ++i) {
    const auto& l = m.limits()[static_cast<std::size_t>(i)];
    q(i) = std::uniform_real_distribution<double>(std::max(l.lower, -3.0),
                                                  std::min(l.upper, 3.0))(rng);
  }
  return q;
}

CellDescription over_the_wire(const CellDescription& cell) {
  narrate_msgs::msg::CellDescription m = nodes::to_msg(cell);
  narrate_msgs::msg::CellDescriptionPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&m)());
  EXPECT_TRUE(type.serialize(&m, &payload));
  narrate_msgs::msg::CellDescription back;
  EXPECT_TRUE(type.deserialize(&payload, &back));
  return nodes::from_msg(back);
}

std::string refusal(const CellDescription& cell) {
  try {
    episode::arm_setups(cell);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CellDescription, TheSimulatedCellDescribesEachArmFromItsUrdf) {
  const CellDescription one = cell_of(sim::Task::Stack);
  ASSERT_EQ(one.arms.size(), 1u);
  const episode::ArmDescription& a = one.arms[0];
  EXPECT_EQ(a.name, "");
  EXPECT_EQ(a.model, "panda");
  EXPECT_EQ(a.base_link, "panda_link0");
  EXPECT_EQ(a.tool_link, "panda_hand_tcp");
  ASSERT_EQ(a.joints.size(), 7u);
  EXPECT_EQ(a.joints.front().name, "panda_joint1");
  EXPECT_EQ(a.joints.back().name, "panda_joint7");
  EXPECT_DOUBLE_EQ(a.joints[3].upper, -0.0698);  // panda_joint4, as its URDF states
  EXPECT_EQ(a.home.size(), 7u);
  EXPECT_EQ(a.finger_joints.size(), 2u);
  EXPECT_DOUBLE_EQ(a.gripper_max_width, 0.08);
  EXPECT_TRUE(a.hand.described());
  EXPECT_NE(a.urdf.find("<robot"), std::string::npos);
  EXPECT_EQ(one.control_period, 0.001);

  const CellDescription two = cell_of(sim::Task::CookSteak);
  ASSERT_EQ(two.arms.size(), 2u);
  EXPECT_EQ(two.arms[0].name, "left");
  EXPECT_EQ(two.arms[1].name, "right");
  EXPECT_NE(two.arms[0].base_position, two.arms[1].base_position);
}

// The arms built from the description are the arms built from the URDF file with the same
// chain: the same forward kinematics and dynamics, to the bit (the in-process run and every
// participant build them this one way).
TEST(CellDescription, ArmsBuiltFromItMatchTheUrdfFileToTheBit) {
  const sim::SceneSpec scene = sim::make_scene(sim::Task::CookSteak, 3);
  const std::vector<episode::ArmSetup> arms = runner::episode_arms(scene);
  ASSERT_EQ(arms.size(), scene.robots.size());
  std::mt19937 rng(11);
  for (std::size_t i = 0; i < arms.size(); ++i) {
    const auto& r = scene.robots[i];
    tracker::ChainSpec chain;
    chain.base_link = "panda_link0";
    chain.tip_link = r.spec.tcp_link;
    chain.world_to_base = r.base.isometry();
    const auto file = tracker::RobotModel::from_urdf_file(r.spec.description.source, chain);
    ASSERT_EQ(arms[i].model.dof(), file.dof());
    for (int n = 0; n < 20; ++n) {
      const Eigen::VectorXd q = random_q(file, rng);
      EXPECT_EQ(arms[i].model.forward(q).matrix(), file.forward(q).matrix());
      EXPECT_EQ(arms[i].model.mass_matrix(q), file.mass_matrix(q));
    }
    EXPECT_EQ(arms[i].tracker.rest_posture.size(), 7);
    EXPECT_EQ(arms[i].gripper.open_width, 0.08);
  }
}

TEST(CellDescription, ItCrossesTheWireUnchanged) {
  const CellDescription cell = cell_of(sim::Task::CookSteak);
  const CellDescription back = over_the_wire(cell);
  EXPECT_EQ(back.source, "sim");
  EXPECT_EQ(back.control_period, cell.control_period);
  ASSERT_EQ(back.arms.size(), cell.arms.size());
  for (std::size_t i = 0; i < cell.arms.size(); ++i) {
    const auto &a = cell.arms[i], &b = back.arms[i];
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.urdf, a.urdf);
    EXPECT_EQ(b.base_position, a.base_position);
    EXPECT_EQ(b.base_orientation.coeffs(), a.base_orientation.coeffs());
    EXPECT_EQ(b.joints, a.joints);
    EXPECT_EQ(b.home, a.home);
    EXPECT_EQ(b.finger_joints, a.finger_joints);
    EXPECT_EQ(b.hand, a.hand);
    EXPECT_EQ(b.max_grasp_force, a.max_grasp_force);
  }
  const auto from_wire = episode::arm_setups(back);
  const auto direct = episode::arm_setups(cell);
  const Eigen::VectorXd q = direct[1].tracker.rest_posture;
  EXPECT_EQ(from_wire[1].model.forward(q).matrix(), direct[1].model.forward(q).matrix());
}

TEST(CellDescription, MoreThanTheSampleCarriesIsRefusedBeforeItIsSent) {
  CellDescription cell = cell_of(sim::Task::Stack);
  cell.arms.resize(5, cell.arms[0]);
  try {
    nodes::to_msg(cell);
    FAIL() << "five arms were sent";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("5 arms"), std::string::npos) << e.what();
  }
}

// The cell's URDF puts each arm under `world` where the description places it: the chain from
// world to a prefixed tool link is the arm's own chain moved to its base.
TEST(CellDescription, TheCellsUrdfPlacesEachArmUnderTheWorldLink) {
  const CellDescription cell = cell_of(sim::Task::CookSteak);
  const std::string urdf = nodes::cell_urdf(cell);
  EXPECT_NE(urdf.find("<link name=\"world\""), std::string::npos);
  EXPECT_NE(urdf.find("world_to_left_panda_link0"), std::string::npos);
  EXPECT_NE(urdf.find("right_panda_joint7"), std::string::npos);
  const auto arms = episode::arm_setups(cell);
  std::mt19937 rng(5);
  for (std::size_t i = 0; i < 2; ++i) {
    tracker::ChainSpec chain;
    chain.base_link = "world";
    chain.tip_link = cell.arms[i].name + "_" + cell.arms[i].tool_link;
    const auto whole = tracker::RobotModel::from_urdf(urdf, chain, "cell");
    EXPECT_EQ(whole.joint_names().front(), cell.arms[i].name + "_panda_joint1");
    for (int n = 0; n < 10; ++n) {
      const Eigen::VectorXd q = random_q(whole, rng);
      EXPECT_TRUE(whole.forward(q).isApprox(arms[i].model.forward(q), 1e-12));
    }
  }
  const std::string single = nodes::cell_urdf(cell_of(sim::Task::Stack));
  EXPECT_NE(single.find("world_to_panda_link0"), std::string::npos);
}

TEST(CellDescription, AJointTheChainDoesNotHaveIsRefusedByName) {
  CellDescription cell = cell_of(sim::Task::CookSteak);
  cell.arms[1].joints[2].name = "panda_joint9";
  const std::string e = refusal(cell);
  EXPECT_NE(e.find("arm 'right'"), std::string::npos) << e;
  EXPECT_NE(e.find("joint 'panda_joint9' is not a moving joint"), std::string::npos) << e;
}

TEST(CellDescription, JointsOutOfOrderMissingOrWithOtherLimitsAreRefused) {
  CellDescription swapped = cell_of(sim::Task::Stack);
  std::swap(swapped.arms[0].joints[0], swapped.arms[0].joints[1]);
  EXPECT_NE(refusal(swapped).find("'panda_joint2' is listed at position 1 but is joint 2"),
            std::string::npos)
      << refusal(swapped);

  CellDescription missing = cell_of(sim::Task::Stack);
  missing.arms[0].joints.pop_back();
  EXPECT_NE(refusal(missing).find("first missing: 'panda_joint7'"), std::string::npos)
      << refusal(missing);

  CellDescription limits = cell_of(sim::Task::Stack);
  limits.arms[0].joints[4].effort = 1000.0;
  EXPECT_NE(refusal(limits).find("joint 'panda_joint5' limits differ"), std::string::npos)
      << refusal(limits);

  CellDescription home = cell_of(sim::Task::Stack);
  home.arms[0].home.push_back(0.0);
  EXPECT_NE(refusal(home).find("home posture has 8 values for 7 joints"), std::string::npos)
      << refusal(home);
}

TEST(CellDescription, AUrdfThatFailsToParseIsRefusedWithItsLine) {
  CellDescription cell = cell_of(sim::Task::CookSteak);
  std::string& urdf = cell.arms[0].urdf;
  const auto at = urdf.find("<limit");
  ASSERT_NE(at, std::string::npos);
  urdf.replace(at, 6, "<limmit");
  const std::string e = refusal(cell);
  EXPECT_EQ(e.rfind("left arm's URDF:", 0), 0u) << e;
  EXPECT_NE(e.find("limmit"), std::string::npos) << e;

  CellDescription tool = cell_of(sim::Task::Stack);
  tool.arms[0].tool_link = "panda_wrist_camera";
  EXPECT_NE(refusal(tool).find("tip link 'panda_wrist_camera' is not in the URDF"),
            std::string::npos)
      << refusal(tool);
}

TEST(CellDescription, AJointWithoutLimitsInItsUrdfIsRefusedByName) {
  CellDescription cell = cell_of(sim::Task::Stack);
  std::string& urdf = cell.arms[0].urdf;
  const std::string limit =
      "<limit lower=\"-2.8973\" upper=\"2.8973\" velocity=\"2.1750\" effort=\"87\"/>";
  const auto joint3 = urdf.find("<joint name=\"panda_joint3\"");
  const auto at = urdf.find(limit, joint3);
  ASSERT_NE(at, std::string::npos) << "the premise: panda_joint3's limit as the URDF writes it";
  urdf.erase(at, limit.size());
  const std::string e = refusal(cell);
  EXPECT_EQ(e.rfind("panda URDF:", 0), 0u) << e;
  EXPECT_NE(e.find("panda_joint3"), std::string::npos) << e;
  EXPECT_NE(e.find("<limit>"), std::string::npos) << e;
}

TEST(CellDescription, ACellWithoutArmsTwoOfOneNameOrNoPeriodIsRefused) {
  CellDescription none = cell_of(sim::Task::Stack);
  none.arms.clear();
  EXPECT_NE(refusal(none).find("has no arm"), std::string::npos);

  CellDescription twins = cell_of(sim::Task::CookSteak);
  twins.arms[1].name = "left";
  EXPECT_NE(refusal(twins).find("two arms are named 'left'"), std::string::npos);

  CellDescription period = cell_of(sim::Task::Stack);
  period.control_period = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(refusal(period).find("control_period must be > 0"), std::string::npos);

  CellDescription gripper = cell_of(sim::Task::Stack);
  gripper.arms[0].max_grasp_force = -1.0;
  EXPECT_NE(refusal(gripper).find("max_grasp_force must be > 0"), std::string::npos);

  CellDescription base = cell_of(sim::Task::Stack);
  base.arms[0].base_orientation.coeffs().setZero();
  EXPECT_NE(refusal(base).find("quaternion not a rotation"), std::string::npos);
}

}  // namespace
}  // namespace narrate
