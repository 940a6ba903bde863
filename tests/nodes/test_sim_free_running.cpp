// The simulator participant on its own clock (--hardware), without DDS and without waiting: a
// fake world and a fake clock the test moves. Which command a cycle applies, what a miss is,
// when the reflex comes, what the link delays and loses (and never loses: the gripper), what is
// counted.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "convert.hpp"
#include "fake_robot_port.hpp"
#include "narrate/core/error.hpp"
#include "sim_free_running.hpp"

namespace narrate::nodes {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using State = FreeRunningRobot::State;

using testing::FakePort;

narrate_msgs::msg::JointCommands command(unsigned long long tick, bool gripper = false) {
  narrate_msgs::msg::JointCommands c;
  c.tick(tick);
  c.arm_count(1);
  c.gripper_set()[0] = gripper;
  c.gripper_width()[0] = 0.02;
  return c;
}

// A robot, its world and its clock (s), with the link `link`.
struct Rig {
  FakePort port;
  double now = 0.0;
  FreeRunningRobot robot;
  explicit Rig(HardwareOptions link = {}, std::uint64_t seed = 1)
      : robot(port, 50, 0.001, link, seed, [this] { return now; }) {
    robot.start();
  }
  // The tracker answers the state that is out after `answer_s`; the next cycle comes.
  void answered_cycle(double answer_s = 0.0002) {
    now += answer_s;
    robot.command(command(robot.tick()));
    now = robot.next_cycle();
    robot.cycle();
  }
  void silent_cycle() {
    now = robot.next_cycle();
    robot.cycle();
  }
};

TEST(FreeRunning, EachCycleAppliesTheNewestCommandThatCameAndStepsWhetherOrNot) {
  Rig r;
  EXPECT_EQ(r.port.holds, 1) << "the arms hold until the first command";
  EXPECT_THAT(r.port.published, ElementsAre(0u));
  r.answered_cycle();
  r.answered_cycle();
  EXPECT_THAT(r.port.applied, ElementsAre(0u, 1u));
  // Two answers came in one cycle: the newer one counts.
  r.robot.command(command(1));
  r.robot.command(command(2));
  r.silent_cycle();
  EXPECT_THAT(r.port.applied, ElementsAre(0u, 1u, 2u));
  // None came: the world steps anyway, with the last torques; a miss.
  r.silent_cycle();
  EXPECT_EQ(r.port.applied.size(), 3u);
  EXPECT_EQ(r.port.steps, 4);
  EXPECT_THAT(r.port.published, ElementsAre(0u, 1u, 2u, 3u, 4u));
  const runner::HardwareFigures f = r.robot.figures();
  EXPECT_EQ(f.cycles, 4);
  EXPECT_EQ(f.missed, 1);
  EXPECT_EQ(f.longest_miss, 1);
  EXPECT_EQ(f.reflexes, 0);
  EXPECT_EQ(r.robot.state(), State::Running);
}

TEST(FreeRunning, MaxMissedCyclesInARowAreAReflexStopThatEndsTheEpisode) {
  HardwareOptions link;
  link.max_missed = 20;
  Rig r(link);
  r.answered_cycle();
  for (int i = 0; i < 19; ++i) r.silent_cycle();
  EXPECT_EQ(r.robot.state(), State::Running) << "19 in a row are tolerated";
  r.answered_cycle();  // the run starts over
  for (int i = 0; i < 19; ++i) r.silent_cycle();
  EXPECT_EQ(r.robot.state(), State::Running);
  r.silent_cycle();
  EXPECT_EQ(r.robot.state(), State::Holding);
  EXPECT_EQ(r.port.holds, 2);
  ASSERT_EQ(r.port.faults.size(), 1u);
  EXPECT_THAT(r.port.faults[0],
              HasSubstr("reflex: communication_constraints_violation: no new command for 20"));
  EXPECT_THAT(r.robot.fault(), HasSubstr("reflex"));
  // Commands no longer move the arms; the episode ends kFaultHold sim seconds later.
  const std::size_t applied = r.port.applied.size();
  while (r.robot.state() == State::Holding) r.answered_cycle();
  EXPECT_EQ(r.port.applied.size(), applied);
  EXPECT_EQ(r.robot.state(), State::Over);
  EXPECT_NEAR(r.port.time() - 0.040, FreeRunningRobot::kFaultHold, 1.5e-3);  // reflex at 40 ms
  const runner::HardwareFigures f = r.robot.figures();
  EXPECT_EQ(f.reflexes, 1);
  EXPECT_EQ(f.longest_miss, 20);
  EXPECT_EQ(f.missed, 39);
}

TEST(FreeRunning, TheLinkHoldsEveryCommandBackByItsLatency) {
  HardwareOptions link;
  link.latency_ms = 2.5;
  Rig r(link);
  r.answered_cycle();  // came at 0.2 ms, through at 2.7 ms
  r.answered_cycle();
  EXPECT_TRUE(r.port.applied.empty());
  r.answered_cycle();  // the cycle at 3 ms: tick 0's
  EXPECT_THAT(r.port.applied, ElementsAre(0u));
  r.answered_cycle();
  EXPECT_THAT(r.port.applied, ElementsAre(0u, 1u));
  const runner::HardwareFigures f = r.robot.figures();
  EXPECT_EQ(f.late, 2) << "ticks 0 and 1's answers were applied with ticks 2 and 3's states out";
  EXPECT_EQ(f.missed, 0) << "before the first command nothing is missed";
  // The answer latency is the tracker's, before the link's delay: 0.2 ms each.
  EXPECT_NEAR(f.answer_ms_median, 0.2, 0.011);
  EXPECT_NEAR(f.answer_ms_max, 0.2, 1e-9);
}

TEST(FreeRunning, TheLinkLosesItsShareOfCommandsTheSameWayForTheSameSeed) {
  auto lost = [](std::uint64_t seed) {
    HardwareOptions link;
    link.loss = 0.3;
    link.max_missed = 1000;
    Rig r(link, seed);
    for (int i = 0; i < 2000; ++i) r.answered_cycle();
    return r.robot.figures();
  };
  const runner::HardwareFigures a = lost(7), b = lost(7), c = lost(9);
  EXPECT_NEAR(static_cast<double>(a.lost), 600.0, 80.0);
  EXPECT_EQ(a.lost, b.lost);
  EXPECT_EQ(a.missed, b.missed);
  EXPECT_NE(a.lost, c.lost);
  EXPECT_EQ(a.answers, 2000);
  EXPECT_GT(a.missed, 0);
}

TEST(FreeRunning, AGripperCommandIsNeverLostNorSkipped) {
  // Two answers in one cycle (the robot stepped once without one): the older one's gripper
  // command comes with the newer one.
  Rig s;
  s.answered_cycle();
  s.silent_cycle();
  s.robot.command(command(1, true));
  s.robot.command(command(2));
  s.silent_cycle();
  ASSERT_THAT(s.port.applied, ElementsAre(0u, 2u));
  EXPECT_THAT(s.port.gripper_set, ElementsAre(false, true));
  s.answered_cycle();
  EXPECT_THAT(s.port.gripper_set, ElementsAre(false, true, false)) << "given once";
  // The link loses a command's torques, not its gripper command: the next command that gets
  // through carries it.
  HardwareOptions link;
  link.loss = 0.5;
  link.max_missed = 1000;
  Rig r(link, 1);
  r.answered_cycle();
  ASSERT_EQ(r.robot.figures().lost, 0) << "the premise: seed 1 lets the first command through";
  r.robot.command(command(r.robot.tick(), true));
  ASSERT_EQ(r.robot.figures().lost, 1) << "the premise: seed 1 loses the second";
  r.silent_cycle();
  while (r.port.applied.size() < 2 && r.robot.tick() < 100) r.answered_cycle();
  ASSERT_EQ(r.port.applied.size(), 2u);
  EXPECT_THAT(r.port.gripper_set, ElementsAre(false, true));
}

TEST(FreeRunning, ACommandThatDoesNotFitTheArmsIsDroppedAndCounted) {
  Rig r;
  r.port.bad_ticks = {1};
  r.answered_cycle();
  r.answered_cycle();
  r.answered_cycle();
  EXPECT_THAT(r.port.applied, ElementsAre(0u, 2u));
  const runner::HardwareFigures f = r.robot.figures();
  EXPECT_EQ(f.bad, 1);
  EXPECT_EQ(f.missed, 1);
  EXPECT_EQ(r.robot.bad_commands(), 1);
  ASSERT_EQ(r.port.drops.size(), 1u);
  EXPECT_EQ(r.port.drops[0].first, 1u);
  EXPECT_THAT(r.port.drops[0].second, HasSubstr("non-finite torque"));
  EXPECT_EQ(r.robot.state(), State::Running);
}

TEST(FreeRunning, APeerThatVanishesHoldsTheArmsAndABadStatusEndsAtOnce) {
  Rig r;
  r.answered_cycle();
  r.robot.peer_lost("the tracker participant vanished");
  EXPECT_EQ(r.robot.state(), State::Holding);
  EXPECT_EQ(r.robot.fault(), "the tracker participant vanished");
  Rig s;
  s.robot.status("", "formulation: unknown symbol 'cube'");
  EXPECT_EQ(s.robot.state(), State::Over);
  EXPECT_THAT(s.robot.bad_input(), HasSubstr("unknown symbol"));
  Rig t;
  t.robot.stop();
  EXPECT_EQ(t.robot.state(), State::Over);
  EXPECT_TRUE(t.robot.stopped());
}

TEST(FreeRunning, ACycleThatBeginsMoreThanAPeriodLateIsAnOverrun) {
  Rig r;
  r.answered_cycle();
  r.now = r.robot.next_cycle() + 0.0015;  // the loop overslept
  r.robot.cycle();
  EXPECT_EQ(r.robot.figures().overruns, 1);
  EXPECT_GE(r.robot.next_cycle(), r.now) << "the cycles after it do not try to catch up";
}

}  // namespace
}  // namespace narrate::nodes
