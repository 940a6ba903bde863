// The simulator participant's lockstep loop on its own, without DDS: a fake world and fake
// writers record what the loop does while the test feeds it the events of a run (a command
// arrives, comes late, comes twice or early, the tracker or the language participant vanishes,
// the episode is over) and checks every transition.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "convert.hpp"
#include "fake_robot_port.hpp"
#include "narrate/core/error.hpp"
#include "narrate/runner/episode_parts.hpp"
#include "sim_lockstep.hpp"

namespace narrate::nodes {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using State = SimLockstep::State;

using testing::FakePort;

narrate_msgs::msg::JointCommands command(unsigned long long tick, bool finished = false,
                                         const std::string& fault = "") {
  narrate_msgs::msg::JointCommands c;
  c.tick(tick);
  c.finished(finished);
  set_fault(c, fault);
  return c;
}

constexpr int kEvery = 5;   // physics ticks per MPC tick, short for the tests
constexpr int kMaxBad = 4;  // bad commands in a row before the tracker is taken as gone

// Plays the other participants: the language participant reports every MPC tick, the tracker
// answers every state it is asked for, until the loop is over or `max_steps` steps are done.
void play(SimLockstep& m, FakePort& port, int max_steps) {
  while (m.state() != State::Over && port.steps < max_steps) {
    switch (m.state()) {
      case State::Publish:
        m.publish();
        break;
      case State::AwaitStatus:
        m.status("", "");
        break;
      case State::AwaitCommand:
        m.command(command(m.due()));
        m.take_command();  // when it was not stepped on arrival
        break;
      case State::Over:
        break;
    }
  }
}

// Plays as above until tick k awaits its command.
void play_to(SimLockstep& m, unsigned long long k) {
  for (int guard = 0; guard < 100'000 && m.state() != State::Over; ++guard) {
    if (m.tick() == k && m.state() == State::AwaitCommand) return;
    if (m.state() == State::Publish)
      m.publish();
    else if (m.state() == State::AwaitStatus)
      m.status("", "");
    else if (!m.take_command())
      m.command(command(m.due()));
  }
}

// Ticks 0 and 1 done; tick 2 awaits tick 1's answer (a plain tick: no MPC work at it).
struct AtTickTwo : ::testing::Test {
  FakePort port;
  SimLockstep m{port, kEvery, true, kMaxBad};
  void SetUp() override {
    play_to(m, 2);
    ASSERT_EQ(m.state(), State::AwaitCommand);
    ASSERT_EQ(m.due(), 1u);
    ASSERT_EQ(port.steps, 2);
  }
};

TEST(SimLockstep, StepKTakesTheAnswerToTickKMinusOneAfterTheLanguageStatus) {
  FakePort port;
  SimLockstep m(port, kEvery, true, kMaxBad);
  ASSERT_EQ(m.state(), State::Publish);
  m.publish();
  EXPECT_THAT(port.mpc_published, ElementsAre(0u));
  ASSERT_EQ(m.state(), State::AwaitStatus) << "tick 0's answer follows its language status";
  EXPECT_EQ(m.status_tick(), 0u);
  m.status("", "");
  ASSERT_EQ(m.state(), State::AwaitCommand);
  EXPECT_EQ(m.due(), 0u);
  EXPECT_TRUE(m.command(command(0)));  // tick 1 is not plain (it takes tick 0's answer)
  EXPECT_EQ(m.state(), State::Publish);
  m.publish();  // tick 1 steps with tick 0's answer again, at once
  EXPECT_THAT(port.applied, ElementsAre(0u, 0u));
  EXPECT_EQ(m.tick(), 2u);
  m.publish();
  ASSERT_EQ(m.state(), State::AwaitCommand);
  EXPECT_EQ(m.due(), 1u);
  play(m, port, 200);
  ASSERT_EQ(port.applied.size(), 200u);
  for (unsigned long long k = 0; k < 200; ++k)
    EXPECT_EQ(port.applied[k], runner::command_tick_of_step(k)) << "step " << k;
  ASSERT_GE(port.published.size(), 200u);
  for (unsigned long long k = 0; k < port.published.size(); ++k)
    EXPECT_EQ(port.published[k], k) << "every tick's state once, in order";
  EXPECT_TRUE(port.again.empty());
  EXPECT_TRUE(m.fault().empty());
}

TEST_F(AtTickTwo, APlainTicksCommandIsSteppedWhereItCameUpToTheNextMpcTick) {
  // Ticks 2, 3, 4 are plain: each answer is stepped on arrival and the next state sent there.
  EXPECT_FALSE(m.command(command(1)));
  EXPECT_FALSE(m.command(command(2)));
  EXPECT_EQ(m.state(), State::AwaitCommand);
  EXPECT_EQ(m.tick(), 4u);
  EXPECT_THAT(port.published, ElementsAre(0u, 1u, 2u, 3u, 4u));
  // Tick 5 is an MPC tick: its state (objects, clock) is the loop's thread's to send.
  EXPECT_TRUE(m.command(command(3)));
  EXPECT_EQ(m.state(), State::Publish);
  EXPECT_EQ(m.tick(), 5u);
  m.publish();
  EXPECT_THAT(port.mpc_published, ElementsAre(0u, 5u));
  EXPECT_EQ(m.state(), State::AwaitCommand) << "tick 5 takes tick 4's answer: no status";
  EXPECT_TRUE(m.command(command(4)));
  EXPECT_EQ(m.tick(), 6u);
  m.publish();
  EXPECT_EQ(m.state(), State::AwaitStatus) << "tick 6 takes tick 5's answer: its status first";
  EXPECT_EQ(m.status_tick(), 5u);
}

TEST(SimLockstep, WithAVideoEveryStepIsTheLoopsThreads) {
  FakePort port;
  SimLockstep m(port, kEvery, false, kMaxBad);
  play_to(m, 2);
  ASSERT_EQ(m.state(), State::AwaitCommand);
  EXPECT_TRUE(m.command(command(1))) << "kept for the loop, which is woken";
  EXPECT_EQ(port.steps, 2);
  EXPECT_EQ(m.state(), State::AwaitCommand);
  EXPECT_TRUE(m.take_command());
  EXPECT_EQ(port.steps, 3);
  EXPECT_EQ(m.state(), State::Publish);
  EXPECT_FALSE(m.take_command()) << "nothing more is here";
}

TEST_F(AtTickTwo, RepeatsAndCommandsAheadOfTheTrackerAreDroppedAnEarlyOneWaits) {
  EXPECT_FALSE(m.command(command(0))) << "applied already";
  EXPECT_FALSE(m.command(command(3))) << "the tracker is never two ticks ahead";
  EXPECT_EQ(port.steps, 2);
  EXPECT_TRUE(m.command(command(2))) << "the next one: it waits its turn";
  EXPECT_EQ(port.steps, 2);
  EXPECT_TRUE(m.command(command(1)));  // stepped; the next one is here, so the loop takes it
  EXPECT_EQ(m.state(), State::Publish);
  m.publish();  // sends tick 3's state and steps with the waiting answer at once
  EXPECT_THAT(port.applied, ElementsAre(0u, 0u, 1u, 2u));
  EXPECT_EQ(m.state(), State::Publish);
  EXPECT_FALSE(m.command(command(2))) << "a resent one";
}

TEST_F(AtTickTwo, ALateCommandMakesTheStatesGoOutAgain) {
  m.late();
  EXPECT_THAT(port.again, ElementsAre(2u));
  EXPECT_EQ(m.state(), State::AwaitCommand);
  EXPECT_FALSE(m.command(command(1)));  // then it comes
  EXPECT_EQ(m.tick(), 3u);
}

TEST_F(AtTickTwo, AVanishedTrackerMakesTheSimulatorHoldTheArmsThenEndTheEpisode) {
  m.tracker_lost("the tracker participant vanished (/tracker/command: liveliness lost)");
  EXPECT_EQ(port.holds, 1);
  EXPECT_EQ(port.steps, 3) << "held, it steps without a command";
  EXPECT_THAT(port.faults, ElementsAre(HasSubstr("tracker participant vanished")));
  play(m, port, 10'000);  // the language participant still reports; no command is awaited
  EXPECT_EQ(m.state(), State::Over);
  EXPECT_NEAR(port.time() - 0.003, SimLockstep::kFaultHold, 0.0015) << "held 0.5 s, then over";
  EXPECT_EQ(port.applied.size(), 2u);
  EXPECT_EQ(port.faults.size(), 1u) << "told once";
  EXPECT_THAT(m.fault(), HasSubstr("tracker participant vanished"));
}

TEST(SimLockstep, AVanishedLanguageParticipantIsAFaultWhileTheTrackerKeepsAnswering) {
  FakePort port;
  SimLockstep m(port, kEvery, true, kMaxBad);
  play(m, port, 6);
  ASSERT_EQ(m.state(), State::Publish);
  m.publish();
  ASSERT_EQ(m.state(), State::AwaitStatus);
  m.language_lost("the language participant vanished (/episode/status: left the domain)");
  EXPECT_EQ(m.state(), State::AwaitCommand) << "the step still takes the tracker's answer";
  EXPECT_THAT(m.fault(), HasSubstr("language participant vanished"));
  for (int i = 0; i < 10'000 && m.state() != State::Over; ++i) {
    ASSERT_NE(m.state(), State::AwaitStatus) << "no status is awaited from a vanished peer";
    if (m.state() == State::Publish) m.publish();
    if (m.state() == State::AwaitCommand) {
      EXPECT_TRUE(m.command(command(m.due()))) << "with a fault the loop's thread steps";
      m.take_command();
    }
  }
  EXPECT_EQ(m.state(), State::Over);
  EXPECT_EQ(port.holds, 0) << "the tracker holds the arms itself";
  EXPECT_NEAR(port.time() - 0.007, SimLockstep::kFaultHold, 0.0015);
}

TEST(SimLockstep, ALanguageErrorEndsTheEpisodeAsBadInput) {
  FakePort port;
  SimLockstep m(port, kEvery, true, kMaxBad);
  m.publish();
  ASSERT_EQ(m.state(), State::AwaitStatus);
  m.status("", "the offline rules do not read \"juggle\"");
  EXPECT_EQ(m.state(), State::Over);
  EXPECT_THAT(m.bad_input(), HasSubstr("juggle"));
  EXPECT_EQ(port.steps, 0);
  EXPECT_FALSE(m.command(command(0))) << "nothing is taken once over";
}

TEST(SimLockstep, ACommandThatDoesNotFitTheArmsIsDroppedCountedAndTheLastGoodOneTaken) {
  FakePort port;
  port.bad_ticks = {3};
  SimLockstep m(port, kEvery, true, kMaxBad);
  play_to(m, 4);  // steps 0..3 done; step 4 needs tick 3's answer
  ASSERT_EQ(m.due(), 3u);
  const int steps = port.steps;
  EXPECT_TRUE(m.command(command(3)));
  EXPECT_EQ(port.steps, steps + 1) << "the step was taken";
  EXPECT_THAT(port.applied, ElementsAre(0u, 0u, 1u, 2u, 2u)) << "tick 2's answer again";
  ASSERT_EQ(port.drops.size(), 1u);
  EXPECT_EQ(port.drops[0].first, 3u);
  EXPECT_THAT(port.drops[0].second, HasSubstr("a non-finite torque"));
  EXPECT_EQ(m.bad_commands(), 1);
  EXPECT_EQ(port.holds, 0);
  EXPECT_EQ(m.fault(), "");
  EXPECT_EQ(m.state(), State::Publish);
  // The next answer is taken as usual; a repeat of the dropped one is not.
  m.publish();
  EXPECT_FALSE(m.command(command(3)));
  EXPECT_TRUE(m.command(command(4)));
  EXPECT_EQ(port.applied.back(), 4u);
}

TEST(SimLockstep, TooManyBadCommandsInARowAreATrackerGoneWrong) {
  FakePort port;
  for (unsigned long long t = 3; t < 3 + kMaxBad; ++t) port.bad_ticks.insert(t);
  SimLockstep m(port, kEvery, true, kMaxBad);
  play_to(m, 4);
  for (int i = 0; i < kMaxBad && m.state() != State::Over && port.holds == 0; ++i) {
    if (m.state() == State::Publish) m.publish();
    if (m.state() == State::AwaitStatus) m.status("", "");
    ASSERT_EQ(m.state(), State::AwaitCommand);
    m.command(command(m.due()));
  }
  EXPECT_EQ(port.holds, 1);
  EXPECT_EQ(m.bad_commands(), kMaxBad);
  EXPECT_EQ(port.drops.size(), static_cast<std::size_t>(kMaxBad - 1)) << "the last one ends it";
  EXPECT_THAT(m.fault(), HasSubstr(std::to_string(kMaxBad) +
                                   " commands in a row did not fit the arms; the last: "
                                   "/tracker/command: a non-finite torque"));
}

TEST(SimLockstep, AFaultTheTrackerReportsHoldsThenEndsTheEpisode) {
  FakePort port;
  SimLockstep m(port, kEvery, true, kMaxBad);
  play_to(m, 3);
  ASSERT_EQ(m.state(), State::AwaitCommand);
  m.command(command(m.due(), false, "the MPC participant vanished (/mpc/trajectory: ...)"));
  EXPECT_THAT(port.faults, ElementsAre(HasSubstr("MPC participant vanished")));
  play(m, port, 10'000);
  EXPECT_EQ(m.state(), State::Over);
  EXPECT_EQ(port.holds, 0) << "the tracker holds them";
  EXPECT_NEAR(port.time() - 0.004, SimLockstep::kFaultHold, 0.0015);
}

TEST(SimLockstep, TheEpisodeIsOverWhenTheWorldIsOverAndSettlesAfterThePlan) {
  FakePort port;
  port.over_after = 40;
  SimLockstep m(port, kEvery, true, kMaxBad);
  play_to(m, 20);
  m.command(command(m.due(), true));  // the executive's plan is done
  EXPECT_TRUE(m.plan_done());
  play(m, port, 10'000);
  EXPECT_EQ(m.state(), State::Over);
  EXPECT_EQ(port.steps, 40);
  EXPECT_EQ(port.finished, 40 - 20) << "from the step that took the finishing answer on";
  EXPECT_TRUE(m.fault().empty());
  FakePort done;
  done.over_after = 0;
  EXPECT_EQ(SimLockstep(done, kEvery, true, kMaxBad).state(), State::Over) << "over before tick 0";
}

TEST(SimLockstep, AStopEndsTheLoopInAnyState) {
  FakePort port;
  SimLockstep m(port, kEvery, true, kMaxBad);
  play(m, port, 7);
  m.stop();
  EXPECT_EQ(m.state(), State::Over);
  EXPECT_TRUE(m.stopped());
  EXPECT_FALSE(m.command(command(m.due())));
  EXPECT_EQ(port.steps, 7);
}

}  // namespace
}  // namespace narrate::nodes
