// The Supervisor with /bin/sh children: line prefixes, who ends the run and with which exit
// code, stopping on a signal, the verdict line, and that nothing is left running afterwards.
// Timeouts here are hang guards only; no assertion depends on how fast anything is.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "launch/sh.hpp"
#include "narrate/launch/launch.hpp"

namespace {

using narrate::launch::LaunchOutcome;
using narrate::launch::ProcessSpec;
using narrate::launch::StopOnSignals;
using narrate::launch::Supervisor;
using narrate::launch::SupervisorOptions;
using ::testing::Contains;
using ::testing::HasSubstr;

using narrate::launch::testing::sh;

// What the Supervisor forwarded; the sinks run on run()'s thread, the test may wait on another.
struct Capture {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<std::string> out, err;

  SupervisorOptions options(bool json = false, double grace = 3.0) {
    SupervisorOptions o;
    o.json = json;
    o.stop_grace_s = grace;
    o.out = [this](const std::string& l) { add(out, l); };
    o.err = [this](const std::string& l) { add(err, l); };
    return o;
  }
  void add(std::vector<std::string>& to, const std::string& line) {
    const std::lock_guard<std::mutex> lock(mutex);
    to.push_back(line);
    changed.notify_all();
  }
  // Waits (hang guard: 60 s) until `count` stdout lines start with `prefix`; returns them.
  std::vector<std::string> wait_for(const std::string& prefix, std::size_t count) {
    std::unique_lock<std::mutex> lock(mutex);
    std::vector<std::string> found;
    changed.wait_for(lock, std::chrono::seconds(60), [&] {
      found.clear();
      for (const auto& l : out)
        if (l.rfind(prefix, 0) == 0) found.push_back(l.substr(prefix.size()));
      return found.size() >= count;
    });
    return found;
  }
};

// Stops the supervisor hard if a test hangs (a broken Supervisor must fail, not block ctest).
class HangGuard {
 public:
  explicit HangGuard(Supervisor& s)
      : thread_([this, &s] {
          std::unique_lock<std::mutex> lock(mutex_);
          if (!done_cv_.wait_for(lock, std::chrono::seconds(90), [this] { return done_; })) {
            ADD_FAILURE() << "hang guard fired";
            s.request_stop(SIGTERM);
            s.request_stop(SIGTERM);  // the second request kills at once
          }
        }) {}
  ~HangGuard() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    done_cv_.notify_all();
    thread_.join();
  }

 private:
  std::mutex mutex_;
  std::condition_variable done_cv_;
  bool done_ = false;
  std::thread thread_;
};

// True while `pid` exists and is not a zombie.
bool running(pid_t pid) {
  if (::kill(pid, 0) != 0) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string all((std::istreambuf_iterator<char>(stat)), {});
  const auto close = all.rfind(')');
  return close == std::string::npos || close + 2 >= all.size() || all[close + 2] != 'Z';
}

// Every process that was started is reaped (the pid no longer exists at all) and this process
// has no child left, zombie or not.
void expect_nothing_left(const LaunchOutcome& outcome, std::size_t started) {
  EXPECT_EQ(outcome.exits.size(), started);
  for (const auto& e : outcome.exits) {
    errno = 0;
    EXPECT_EQ(::kill(e.pid, 0), -1) << e.name << " (pid " << e.pid << ") still exists";
    EXPECT_EQ(errno, ESRCH) << e.name;
  }
  errno = 0;
  EXPECT_EQ(::waitpid(-1, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD) << "an unreaped child is left";
}

const narrate::launch::ProcessExit* exit_of(const LaunchOutcome& o, const std::string& name) {
  for (const auto& e : o.exits)
    if (e.name == name) return &e;
  return nullptr;
}

TEST(Supervisor, PrefixesEveryLineOfStdoutAndStderr) {
  Capture cap;
  Supervisor s({sh("a", "echo one; echo two >&2; printf 'no newline'", true),
                sh("b", "echo three; echo four >&2")},
               cap.options());
  const HangGuard guard(s);
  const LaunchOutcome o = s.run();
  EXPECT_EQ(o.exit_code, 0);
  EXPECT_THAT(cap.out, Contains("[a] one"));
  EXPECT_THAT(cap.out, Contains("[a] no newline"));
  EXPECT_THAT(cap.err, Contains("[a] two"));
  // b may or may not have run to its end before the episode ended and it got SIGINT; whatever
  // it wrote is prefixed and on the right stream.
  for (const auto& l : cap.out) EXPECT_TRUE(l.rfind("[a] ", 0) == 0 || l == "[b] three") << l;
  for (const auto& l : cap.err)
    EXPECT_TRUE(l.rfind("[a] ", 0) == 0 || l == "[b] four" || l.rfind("[launch] ", 0) == 0) << l;
  expect_nothing_left(o, 2);
}

TEST(Supervisor, ForwardsEveryLineBeforeTheRunEnds) {
  Capture cap;
  // The episode waits for the other to finish writing, so every line must arrive.
  const auto dir = std::filesystem::temp_directory_path() /
                   ("narrate_launch_" + std::to_string(::getpid()) + "_lines");
  std::filesystem::create_directories(dir);
  const std::string done = (dir / "done").string();
  Supervisor s({sh("ep", "while [ ! -f " + done + " ]; do sleep 0.01; done; echo end", true),
                sh("many",
                   "i=0; while [ $i -lt 2000 ]; do echo line$i; i=$((i+1)); done; "
                   "touch " +
                       done + "; exec sleep 100")},
               cap.options());
  const HangGuard guard(s);
  const LaunchOutcome o = s.run();
  std::filesystem::remove_all(dir);
  EXPECT_EQ(o.exit_code, 0);
  std::vector<std::string> many;
  for (const auto& l : cap.out)
    if (l.rfind("[many] ", 0) == 0) many.push_back(l);
  ASSERT_EQ(many.size(), 2000u);
  for (std::size_t i = 0; i < many.size(); ++i)
    EXPECT_EQ(many[i], "[many] line" + std::to_string(i));
  expect_nothing_left(o, 2);
}

TEST(Supervisor, EpisodeExitCodeIsTheRunsAndTheOthersGetSigint) {
  Capture cap;
  Supervisor s({sh("worker", "exec sleep 100"), sh("episode", "echo done; exit 5", true)},
               cap.options());
  const HangGuard guard(s);
  const LaunchOutcome o = s.run();
  EXPECT_EQ(o.cause, LaunchOutcome::Cause::EpisodeEnded);
  EXPECT_EQ(o.exit_code, 5);
  EXPECT_EQ(o.node, "episode");
  ASSERT_NE(exit_of(o, "worker"), nullptr);
  EXPECT_FALSE(exit_of(o, "worker")->exited);
  EXPECT_EQ(exit_of(o, "worker")->signal, SIGINT);
  expect_nothing_left(o, 2);
}

TEST(Supervisor, EpisodeKilledBySignalGives128PlusSignal) {
  Capture cap;
  Supervisor s({sh("episode", "kill -9 $$", true), sh("other", "exec sleep 100")}, cap.options());
  const HangGuard guard(s);
  const LaunchOutcome o = s.run();
  EXPECT_EQ(o.cause, LaunchOutcome::Cause::EpisodeEnded);
  EXPECT_EQ(o.exit_code, 128 + SIGKILL);
  EXPECT_THAT(o.message, HasSubstr("killed by signal 9"));
  expect_nothing_left(o, 2);
}

TEST(Supervisor, AFailingNodeStopsEveryoneAndIsNamed) {
  Capture cap;
  Supervisor s({sh("sim", "echo waiting; exec sleep 100", true), sh("mpc", "exec sleep 100"),
                sh("tracker", "echo bad input >&2; exit 3")},
               cap.options());
  const HangGuard guard(s);
  const LaunchOutcome o = s.run();
  EXPECT_EQ(o.cause, LaunchOutcome::Cause::NodeFailed);
  EXPECT_EQ(o.exit_code, narrate::launch::kExitNodeFailed);
  EXPECT_EQ(o.node, "tracker");
  EXPECT_THAT(o.message, HasSubstr("\"tracker\" exited with status 3"));
  EXPECT_THAT(cap.err, Contains("[tracker] bad input"));
  EXPECT_THAT(cap.err, Contains(HasSubstr("[launch] node \"tracker\" exited with status 3")));
  // The node's own last words come before the launch's message about it.
  const auto words = std::find(cap.err.begin(), cap.err.end(), "[tracker] bad input");
  const auto message = std::find_if(cap.err.begin(), cap.err.end(), [](const std::string& l) {
    return l.rfind("[launch] node \"tracker\"", 0) == 0;
  });
  EXPECT_LT(words, message);
  expect_nothing_left(o, 3);
}

TEST(Supervisor, ANodeRejectingItsFlagsMakesTheLaunchBadInput) {
  Capture cap;
  Supervisor s({sh("sim", "exec sleep 100", true), sh("mpc", "echo 'unknown flag' >&2; exit 2")},
               cap.options());
  const HangGuard guard(s);
  const LaunchOutcome o = s.run();
  EXPECT_EQ(o.cause, LaunchOutcome::Cause::NodeFailed);
  EXPECT_EQ(o.exit_code, narrate::launch::kExitBadInput);
  EXPECT_EQ(o.node, "mpc");
  expect_nothing_left(o, 2);
}

TEST(Supervisor, ANodeKilledBySignalIsAFailureToo) {
  Capture cap;
  Supervisor s({sh("sim", "exec sleep 100", true), sh("language", "kill -TERM $$")}, cap.options());
  const HangGuard guard(s);
  const LaunchOutcome o = s.run();
  EXPECT_EQ(o.cause, LaunchOutcome::Cause::NodeFailed);
  EXPECT_EQ(o.node, "language");
  EXPECT_THAT(o.message, HasSubstr("killed by signal 15"));
  expect_nothing_left(o, 2);
}

TEST(Supervisor, ANodeThatExitsZeroEarlyDoesNotEndTheRun) {
  Capture cap;
  const auto dir = std::filesystem::temp_directory_path() /
                   ("narrate_launch_" + std::to_string(::getpid()) + "_zero");
  std::filesystem::create_directories(dir);
  const std::string flag = (dir / "left").string();
  Supervisor s(
      {sh("sim", "while [ ! -f " + flag + " ]; do sleep 0.01; done; sleep 0.1; exit 1", true),
       sh("early", "touch " + flag + "; exit 0")},
      cap.options());
  const HangGuard guard(s);
  const LaunchOutcome o = s.run();
  std::filesystem::remove_all(dir);
  EXPECT_EQ(o.cause, LaunchOutcome::Cause::EpisodeEnded);
  EXPECT_EQ(o.exit_code, 1);
  // Done with its part: nothing that reads like a fault is said about it.
  for (const auto& l : cap.err) EXPECT_THAT(l, ::testing::Not(HasSubstr("early"))) << l;
  ASSERT_NE(exit_of(o, "early"), nullptr);
  EXPECT_TRUE(exit_of(o, "early")->clean());
  expect_nothing_left(o, 2);
}

TEST(Supervisor, SigintStopsEveryChildAndKillsTheStubborn) {
  Capture cap;
  // "stubborn" ignores SIGINT (so does the sleep it starts): it needs the SIGKILL after the grace
  // period. "polite" dies of the SIGINT itself.
  Supervisor s({sh("polite", "echo pid $$; exec sleep 100", true),
                sh("stubborn", "trap '' INT; echo pid $$; while :; do sleep 0.05; done")},
               cap.options(false, 0.3));
  const HangGuard guard(s);
  const StopOnSignals signals(s);
  std::thread interrupter([&] {
    cap.wait_for("[polite] pid ", 1);
    cap.wait_for("[stubborn] pid ", 1);
    ::kill(::getpid(), SIGINT);  // as a terminal's Ctrl-C reaches the launcher
  });
  const LaunchOutcome o = s.run();
  interrupter.join();
  EXPECT_EQ(o.cause, LaunchOutcome::Cause::Interrupted);
  EXPECT_EQ(o.exit_code, 128 + SIGINT);
  EXPECT_THAT(cap.err, Contains(HasSubstr("[launch] got SIGINT")));
  EXPECT_THAT(cap.err, Contains(HasSubstr("\"stubborn\" did not stop within 0.3 s")));
  ASSERT_NE(exit_of(o, "stubborn"), nullptr);
  EXPECT_EQ(exit_of(o, "stubborn")->signal, SIGKILL);
  ASSERT_NE(exit_of(o, "polite"), nullptr);
  EXPECT_EQ(exit_of(o, "polite")->signal, SIGINT);
  for (const char* name : {"[polite] pid ", "[stubborn] pid "}) {
    const auto found = cap.wait_for(name, 1);
    ASSERT_EQ(found.size(), 1u);
    const pid_t pid = static_cast<pid_t>(std::stol(found[0]));
    errno = 0;
    EXPECT_EQ(::kill(pid, 0), -1) << name << pid;
    EXPECT_EQ(errno, ESRCH);
  }
  expect_nothing_left(o, 2);
}

TEST(Supervisor, KillsWhatAChildLeavesInItsProcessGroup) {
  Capture cap;
  // The background sleep ignores SIGINT (as background jobs of a non-interactive shell do) and
  // keeps the pipe open after its shell has gone; the group kill must take it too.
  Supervisor s({sh("ep", "exec sleep 100", true), sh("parent", "sleep 100 & echo child $!; wait")},
               cap.options());
  const HangGuard guard(s);
  std::thread stopper([&] {
    cap.wait_for("[parent] child ", 1);
    s.request_stop(SIGINT);
  });
  const LaunchOutcome o = s.run();
  stopper.join();
  EXPECT_EQ(o.cause, LaunchOutcome::Cause::Interrupted);
  const auto found = cap.wait_for("[parent] child ", 1);
  ASSERT_EQ(found.size(), 1u);
  for (const auto& pid_text : found) {
    const pid_t pid = static_cast<pid_t>(std::stol(pid_text));
    // Reparented to init, it may be a zombie for a moment: it must not be running.
    for (int i = 0; i < 500 && running(pid); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // hang guard, not a timing
    EXPECT_FALSE(running(pid)) << "grandchild " << pid << " survived";
  }
  expect_nothing_left(o, 2);
}

TEST(Supervisor, JsonVerdictIsTheLastStdoutLineUnprefixed) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("narrate_launch_" + std::to_string(::getpid()) + "_json");
  std::filesystem::create_directories(dir);
  const std::string ready = (dir / "ready").string();
  // "late" writes a line after the episode has ended (on its SIGINT): it must still come before
  // the verdict. The episode waits until late's trap is set.
  const std::string late =
      "trap 'echo bye; exit 0' INT; touch " + ready + "; while :; do sleep 0.05; done";
  const std::string episode = "while [ ! -f " + ready + " ]; do sleep 0.01; done; " +
                              R"(echo '{"progress": 1}'; echo plain; echo '{"success": true}')";
  for (const bool json : {true, false}) {
    SCOPED_TRACE(json ? "--json" : "no --json");
    std::filesystem::remove(ready);
    Capture cap;
    Supervisor s({sh("late", late), sh("sim", episode, true)}, cap.options(json));
    const HangGuard guard(s);
    const LaunchOutcome o = s.run();
    EXPECT_EQ(o.exit_code, 0);
    ASSERT_FALSE(cap.out.empty());
    EXPECT_THAT(cap.out, Contains("[sim] {\"progress\": 1}"));
    EXPECT_THAT(cap.out, Contains("[sim] plain"));
    EXPECT_THAT(cap.out, Contains("[late] bye"));
    if (json) {
      EXPECT_EQ(cap.out.back(), "{\"success\": true}");
      EXPECT_EQ(o.verdict, "{\"success\": true}");
      EXPECT_THAT(cap.out, ::testing::Not(Contains("[sim] {\"success\": true}")));
    } else {
      EXPECT_THAT(cap.out, Contains("[sim] {\"success\": true}"));
      EXPECT_FALSE(o.verdict);
    }
    expect_nothing_left(o, 2);
  }
  std::filesystem::remove_all(dir);
}

TEST(Supervisor, AProcessThatCannotStartStopsTheOthers) {
  Capture cap;
  Supervisor s({sh("first", "exec sleep 100"), {"missing", {"/nonexistent/narrate"}, true}},
               cap.options());
  const HangGuard guard(s);
  const LaunchOutcome o = s.run();
  EXPECT_EQ(o.cause, LaunchOutcome::Cause::StartFailed);
  EXPECT_EQ(o.exit_code, narrate::launch::kExitNodeFailed);
  EXPECT_EQ(o.node, "missing");
  EXPECT_THAT(o.message, HasSubstr("/nonexistent/narrate"));
  expect_nothing_left(o, 1);
}

TEST(Supervisor, RejectsTwoEpisodesAnEmptyArgvAndANegativeLimit) {
  EXPECT_THROW(Supervisor({sh("a", "true", true), sh("b", "true", true)}, {}),
               std::invalid_argument);
  EXPECT_THROW(Supervisor({{"a", {}, true}}, {}), std::invalid_argument);
  SupervisorOptions o;
  o.max_running = -1;
  EXPECT_THROW(Supervisor({sh("a", "true")}, o), std::invalid_argument);
}

// ---- Batches (narrate bench): no episode process, every process an independent job --------

TEST(SupervisorBatch, RunsEveryJobAtMostMaxRunningAtOnceAndGivesEachItsVerdict) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("narrate_batch_" + std::to_string(::getpid()) + "_limit");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string d = dir.string(), seen = d + "_seen";
  std::filesystem::remove(seen);
  // Each job marks itself running, counts the jobs running with it, and says so in its verdict.
  // "first" waits until a second job runs beside it (with max_running 2 one does), the others
  // until "first" has seen one: a handshake, so no job can come and go unseen.
  const auto job = [&](const std::string& name, const std::string& wait) {
    return sh(name, "touch " + d + "/" + name + "; " + wait + "n=$(ls " + d +
                        " | wc -l); echo progress; echo '{\"running\": '$n'}'; rm " + d + "/" +
                        name);
  };
  std::vector<ProcessSpec> jobs{
      job("first",
          "while [ $(ls " + d + " | wc -l) -lt 2 ]; do sleep 0.01; done; touch " + seen + "; ")};
  for (int i = 2; i <= 6; ++i)
    jobs.push_back(
        job("job" + std::to_string(i), "while [ ! -f " + seen + " ]; do sleep 0.01; done; "));
  jobs.push_back(sh("fails", "echo oops >&2; exit 4"));
  Capture cap;
  SupervisorOptions o = cap.options(true);
  o.max_running = 2;
  std::vector<narrate::launch::ProcessExit> told;
  o.on_exit = [&](const narrate::launch::ProcessExit& e) { told.push_back(e); };
  Supervisor s(jobs, o);
  const HangGuard guard(s);
  const LaunchOutcome out = s.run();
  std::filesystem::remove_all(dir);
  std::filesystem::remove(seen);
  EXPECT_EQ(out.cause, LaunchOutcome::Cause::BatchDone);
  EXPECT_EQ(out.exit_code, 0);
  ASSERT_EQ(told.size(), jobs.size());
  int most = 0;
  for (const auto& e : told) {
    if (e.name == "fails") {
      EXPECT_EQ(e.code, 4);  // a failing job ends nothing: the others ran too
      EXPECT_FALSE(e.verdict);
      continue;
    }
    EXPECT_TRUE(e.exited && e.code == 0) << e.name << " " << e.describe();
    ASSERT_TRUE(e.verdict) << e.name;
    const int running = nlohmann::json::parse(*e.verdict)["running"].get<int>();
    EXPECT_LE(running, 2) << e.name;
    most = std::max(most, running);
  }
  EXPECT_EQ(most, 2);  // "first" saw a second job beside it
  // Verdicts are kept, not forwarded; other lines are, with their prefixes.
  EXPECT_THAT(cap.out, Contains("[job3] progress"));
  EXPECT_THAT(cap.err, Contains("[fails] oops"));
  for (const auto& l : cap.out) EXPECT_THAT(l, ::testing::Not(HasSubstr("running"))) << l;
  expect_nothing_left(out, jobs.size());
}

TEST(SupervisorBatch, StartsJobsInOrder) {
  Capture cap;
  SupervisorOptions o = cap.options();
  o.max_running = 1;
  std::vector<std::string> order;
  o.on_exit = [&](const narrate::launch::ProcessExit& e) { order.push_back(e.name); };
  Supervisor s({sh("a", "true"), sh("b", "true"), sh("c", "true")}, o);
  const HangGuard guard(s);
  const LaunchOutcome out = s.run();
  EXPECT_EQ(order, (std::vector<std::string>{"a", "b", "c"}));
  expect_nothing_left(out, 3);
}

TEST(SupervisorBatch, AStopRequestStopsTheRunningJobsAndStartsNoMore) {
  Capture cap;
  SupervisorOptions o = cap.options(false, 0.3);
  o.max_running = 2;
  o.tag = "bench";  // the prefix of its own messages
  Supervisor s({sh("a", "echo up; exec sleep 100"), sh("b", "echo up; exec sleep 100"),
                sh("c", "echo up; exec sleep 100")},
               o);
  const HangGuard guard(s);
  std::thread stopper([&] {
    cap.wait_for("[a] up", 1);
    cap.wait_for("[b] up", 1);
    s.request_stop(SIGINT);
  });
  const LaunchOutcome out = s.run();
  stopper.join();
  EXPECT_EQ(out.cause, LaunchOutcome::Cause::Interrupted);
  EXPECT_EQ(out.exit_code, 128 + SIGINT);
  EXPECT_THAT(cap.err, Contains(HasSubstr("[bench] got SIGINT; stopping all")));
  EXPECT_EQ(exit_of(out, "c"), nullptr);  // never started
  for (const char* name : {"a", "b"}) {
    ASSERT_NE(exit_of(out, name), nullptr) << name;
    EXPECT_TRUE(exit_of(out, name)->interrupted);
    EXPECT_TRUE(exit_of(out, name)->clean()) << exit_of(out, name)->describe();
  }
  expect_nothing_left(out, 2);
}

TEST(SupervisorBatch, AnEmptyBatchIsDone) {
  Supervisor s({}, {});
  const LaunchOutcome out = s.run();
  EXPECT_EQ(out.cause, LaunchOutcome::Cause::BatchDone);
  EXPECT_TRUE(out.exits.empty());
}

}  // namespace
