// The last line of a launch in plain words: an episode that succeeded, one that failed and why,
// a participant that vanished, a node that rejected its flags, Ctrl-C. The runs are real
// Supervisor runs of /bin/sh children that behave as the participants do at the end of an
// episode (the episode node prints its verdict and exits; the others get SIGINT).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include "launch/sh.hpp"
#include "narrate/launch/launch.hpp"

namespace {

using narrate::launch::describe_outcome;
using narrate::launch::LaunchOutcome;
using narrate::launch::ProcessExit;
using narrate::launch::ProcessSpec;
using narrate::launch::Supervisor;
using narrate::launch::SupervisorOptions;

using narrate::launch::testing::sh;

// A launch of sim (the episode, running `sim`) and language, mpc and tracker (`others[i]`, or
// waiting to be stopped); returns how it ended. Lines go nowhere.
LaunchOutcome launch(const std::string& sim, std::vector<std::string> others = {}) {
  others.resize(3, "exec sleep 100");
  SupervisorOptions o;
  o.json = true;
  o.print_verdict = false;
  o.stop_grace_s = 5.0;
  o.out = [](const std::string&) {};
  o.err = [](const std::string&) {};
  Supervisor s({sh("sim", sim, true), sh("language", others[0]), sh("mpc", others[1]),
                sh("tracker", others[2])},
               o);
  return s.run();
}

const std::string kSuccess =
    R"(echo 'SUCCESS: task stack'; echo '{"task": "stack", "seed": 1, "success": true, )"
    R"("time_s": 15.652, "reasons": []}')";

TEST(LaunchOutcomeWords, ASuccessSaysSoWithTheEpisodesFacts) {
  // The language participant is done first (it exits 0 as it sees the verdict): that is normal.
  const LaunchOutcome o = launch(kSuccess, {"exit 0"});
  EXPECT_EQ(o.exit_code, 0);
  EXPECT_EQ(describe_outcome(o),
            "episode succeeded: stack, seed 1, 15.7 s sim time; 4 participants stopped cleanly");
}

TEST(LaunchOutcomeWords, ATaskFailureSaysWhy) {
  const LaunchOutcome o =
      launch(R"(echo '{"task": "pyramid", "seed": 3, "success": false, "time_s": 30.0, "reasons": )"
             R"(["red_cube: not on the table", "time limit reached at step 7", "collision: a", )"
             R"("collision: b"]}'; exit 1)");
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_EQ(describe_outcome(o),
            "episode failed: pyramid, seed 3, 30.0 s sim time: red_cube: not on the table; time "
            "limit reached at step 7 (and 2 more); 4 participants stopped cleanly");
}

TEST(LaunchOutcomeWords, AVanishedParticipantIsNamedWithHowItEnded) {
  // Killed without a word: the launcher sees it die before the simulator can judge.
  const LaunchOutcome killed = launch("exec sleep 100", {"exec sleep 100", "kill -9 $$"});
  EXPECT_EQ(killed.exit_code, narrate::launch::kExitNodeFailed);
  EXPECT_EQ(describe_outcome(killed),
            "episode stopped: \"mpc\" was killed by signal 9 (Killed) before the episode ended; "
            "the other 3 participants stopped cleanly");
  // Noticed by the simulator first (the MPC stopped answering), which judges and exits 3; the
  // MPC then stops when asked but says it failed. The simulator waits until the MPC's trap is
  // set.
  const std::string trapped =
      ::testing::TempDir() + "narrate_outcome_" + std::to_string(::getpid()) + "_trapped";
  std::remove(trapped.c_str());
  const LaunchOutcome noticed = launch(
      "while [ ! -f " + trapped + " ]; do sleep 0.01; done; " +
          R"J(echo '{"task": "stack", "seed": 2, "success": false, "time_s": 4.31, "reasons": )J"
          R"J(["participant vanished: the MPC participant vanished (/mpc/trajectory: )J"
          R"J(liveliness lost)"]}'; exit 3)J",
      {"exec sleep 100", "trap 'exit 3' INT; touch " + trapped + "; while :; do sleep 0.05; done"});
  std::remove(trapped.c_str());
  EXPECT_EQ(noticed.exit_code, 3);
  EXPECT_EQ(describe_outcome(noticed),
            "episode failed: stack, seed 2, 4.3 s sim time: participant vanished: the MPC "
            "participant vanished (/mpc/trajectory: liveliness lost); 3 of 4 participants stopped "
            "cleanly (\"mpc\" exited with status 3)");
}

TEST(LaunchOutcomeWords, ANodeThatRejectsItsFlagsMeansTheEpisodeDidNotRun) {
  const LaunchOutcome o = launch("exec sleep 100", {"exec sleep 100", "echo bad >&2; exit 2"});
  EXPECT_EQ(o.exit_code, narrate::launch::kExitBadInput);
  EXPECT_EQ(describe_outcome(o),
            "episode not run: \"mpc\" rejected its input (status 2; its message is above); the "
            "other 3 participants stopped cleanly");
  const LaunchOutcome sim = launch("echo 'unknown task' >&2; exit 2");
  EXPECT_EQ(describe_outcome(sim),
            "episode not run: \"sim\" rejected its input (status 2; its message is above); 4 "
            "participants stopped cleanly");
}

TEST(LaunchOutcomeWords, AnEpisodeNodeWithoutAVerdictAndAStubbornNode) {
  LaunchOutcome o;
  o.cause = LaunchOutcome::Cause::EpisodeEnded;
  o.exit_code = 128 + SIGSEGV;
  o.node = "sim";
  ProcessExit sim;
  sim.name = "sim";
  sim.episode = true;
  sim.signal = SIGSEGV;
  ProcessExit tracker;
  tracker.name = "tracker";
  tracker.signal = SIGKILL;
  tracker.interrupted = tracker.forced = true;
  o.exits = {sim, tracker};
  EXPECT_EQ(describe_outcome(o),
            "episode node \"sim\" was killed by signal 11 (Segmentation fault) without a verdict; "
            "0 of 2 participants stopped cleanly (\"sim\" was killed by signal 11 (Segmentation "
            "fault), \"tracker\" did not stop when asked and was killed)");
}

TEST(LaunchOutcomeWords, CtrlCSaysTheEpisodeWasStopped) {
  SupervisorOptions opts;
  opts.out = [](const std::string&) {};
  opts.err = [](const std::string&) {};
  Supervisor s({sh("sim", "exec sleep 100", true), sh("mpc", "exec sleep 100")}, opts);
  s.request_stop(SIGINT);  // before run(): taken at its first turn
  const LaunchOutcome o = s.run();
  EXPECT_EQ(describe_outcome(o),
            "episode stopped by SIGINT before it ended; 2 participants stopped cleanly");
}

}  // namespace
