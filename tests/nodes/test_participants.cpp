// The pipeline as separate DDS participants (narrate launch / narrate node): the same episode
// as in one process, to the bit; concurrent runs apart by partition; a participant that
// vanishes is noticed, named, and the arms hold.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
extern "C" {  // glibc 2.36's <sys/pidfd.h> lacks its own extern "C"
#include <sys/pidfd.h>
}

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <future>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include <narrate_msgs/CellPubSubTypes.h>
#include <narrate_msgs/EpisodePubSubTypes.h>
#include <narrate_msgs/FormulationPubSubTypes.h>
#include <narrate_msgs/StandardPubSubTypes.h>

#include "cli/run_cli.hpp"
#include "language/fake_openai_server.hpp"
#include "narrate/dds/bus.hpp"

extern char** environ;

namespace narrate {
namespace {

using nlohmann::json;
using testing::CliRun;
using ::testing::HasSubstr;

const std::string kLaunch = std::string(NARRATE_SOURCE_DIR) + "/components/launch/";

// The last stdout line of a run as JSON (its verdict); nullopt when there is none.
std::optional<json> verdict_of(const std::string& out) {
  const auto end = out.find_last_not_of('\n');
  if (end == std::string::npos) return std::nullopt;
  const auto start = out.rfind('\n', end);
  const std::string line = out.substr(start == std::string::npos ? 0 : start + 1, end - start);
  if (!json::accept(line)) return std::nullopt;
  return json::parse(line);
}

// A participant of the test's own in `partition`.
dds::BusOptions in_partition(const std::string& partition, const std::string& name) {
  dds::BusOptions b;
  b.partition = partition;
  b.name = name;
  return b;
}

std::string unique_partition(const std::string& what) {
  return "test-" + what + "-" + std::to_string(getpid());
}

// Whether two verdicts are the same episode: same outcome, same final poses (1e-9), same path.
::testing::AssertionResult same_episode(const std::optional<json>& multi,
                                        const std::optional<json>& single) {
  if (!multi || !single)
    return ::testing::AssertionFailure()
           << (multi ? "" : "no multi-process verdict ") << (single ? "" : "no in-process verdict");
  const json& m = *multi;
  const json& s = *single;
  std::ostringstream diff;
  for (const char* key : {"success", "collision", "code_failure", "time_s", "steps_done"})
    if (m[key] != s[key]) diff << key << ": " << m[key] << " vs " << s[key] << "; ";
  if (m["mpc"]["solves"] != s["mpc"]["solves"])
    diff << "mpc.solves: " << m["mpc"]["solves"] << " vs " << s["mpc"]["solves"] << "; ";
  if (m["ee_distance_m"].get<double>() != s["ee_distance_m"].get<double>())
    diff << "ee_distance_m: " << m["ee_distance_m"] << " vs " << s["ee_distance_m"] << "; ";
  if (m["final_objects"].size() != s["final_objects"].size())
    diff << "final_objects: " << m["final_objects"].size() << " vs " << s["final_objects"].size()
         << "; ";
  else
    for (const auto& [name, p] : s["final_objects"].items())
      for (int i = 0; i < 3; ++i)
        if (!(std::abs(m["final_objects"][name][i].get<double>() - p[i].get<double>()) <= 1e-9))
          diff << name << "[" << i << "]: " << m["final_objects"][name][i] << " vs " << p[i]
               << "; ";
  if (diff.str().empty()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << diff.str();
}

// A launch file of the four Stack participants whose simulator takes `sim_args` too; returns
// its path (in the test's temporary directory).
std::string stack_launch_file(const std::string& what, const std::string& sim_args) {
  const std::string file = ::testing::TempDir() + what + "_" + std::to_string(getpid()) + ".yaml";
  std::ofstream f(file);
  f << "nodes:\n"
       "  - {name: sim, node: sim, episode: true,\n"
       "     args: [--task, stack, "
    << sim_args
    << "]}\n"
       "  - {name: language, node: language, args: [--task, stack]}\n"
       "  - {name: mpc, node: mpc, args: [--task, stack]}\n"
       "  - {name: tracker, node: tracker, args: [--task, stack]}\n";
  return file;
}

TEST(Participants, AMultiProcessRunIsTheInProcessRunAndConcurrentRunsStayApart) {
  // Two launches at once on the same domain, kept apart by their partitions.
  auto a = std::async(std::launch::async, [] {
    return testing::run_narrate("launch " + kLaunch + "stack.yaml --seed 2 --json --partition " +
                                unique_partition("a"));
  });
  auto b = std::async(std::launch::async, [] {
    return testing::run_narrate("launch " + kLaunch + "stack.yaml --seed 3 --json --partition " +
                                unique_partition("b"));
  });
  const CliRun ra = a.get(), rb = b.get();
  ASSERT_EQ(ra.code, 0) << ra.err;
  ASSERT_EQ(rb.code, 0) << rb.err;
  EXPECT_THAT(ra.out, HasSubstr("[sim] "));
  EXPECT_THAT(ra.out, HasSubstr("plan (offline"));
  const CliRun sa = testing::run_narrate("run --task stack --seed 2 --json --quiet");
  const CliRun sb = testing::run_narrate("run --task stack --seed 3 --json --quiet");
  EXPECT_TRUE(same_episode(verdict_of(ra.out), verdict_of(sa.out)));
  EXPECT_TRUE(same_episode(verdict_of(rb.out), verdict_of(sb.out)));
  ASSERT_TRUE(verdict_of(ra.out));
  EXPECT_TRUE((*verdict_of(ra.out))["success"]);
}

TEST(Participants, AStreamThatLosesSamplesAsksAgainAndTheRunStaysTheInProcessRun) {
  // The 1 kHz streams are best effort: here every writer of /robot/state and /tracker/command
  // loses every 251st sample (and every 251st resend). The simulator's step takes the answer to
  // the previous tick's state, so a lost state or a lost command can each stall it; asking again
  // must recover every one, in the same order, without a tick lost or taken twice (a stall ends
  // the run after 20 s without progress).
  const std::string file = stack_launch_file("lossy", "--time-limit, '3', --wait-timeout, '20'");
  setenv("NARRATE_DDS_DROP_EVERY", "251", 1);
  const CliRun m = testing::run_narrate("launch " + file + " --seed 2 --json --partition " +
                                        unique_partition("lossy"));
  unsetenv("NARRATE_DDS_DROP_EVERY");
  std::remove(file.c_str());
  ASSERT_EQ(m.code, 1) << m.err;  // 3 s are too short for the whole stack
  const CliRun s = testing::run_narrate("run --task stack --seed 2 --time-limit 3 --json --quiet");
  EXPECT_TRUE(same_episode(verdict_of(m.out), verdict_of(s.out)));
  ASSERT_TRUE(verdict_of(m.out));
  EXPECT_GT((*verdict_of(m.out))["mpc"]["solves"].get<int>(), 20);
}

TEST(Participants, ARunOnAHostWithoutMulticastFindsItsPeers) {
  // A network namespace of its own has nothing but a loopback, which has no multicast: discovery
  // must reach this host's participants by unicast.
  if (std::system("unshare -rn true >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "this machine gives no user and network namespaces (unshare -rn)";
  const CliRun m = testing::run_command(
      "unshare -rn sh -c 'ip link set lo up && "
      "if ip -o link | grep -q MULTICAST; then echo premise: an interface has multicast >&2; "
      "exit 99; fi; exec " +
      std::string(NARRATE_BIN) + " launch " + kLaunch + "stack.yaml --seed 2 --json'");
  ASSERT_EQ(m.code, 0) << m.err;
  const auto verdict = verdict_of(m.out);
  ASSERT_TRUE(verdict) << m.out;
  EXPECT_TRUE((*verdict)["success"]) << m.out;
}

TEST(Participants, AnObserverJoinsTheRunAndSeesPlanAndFormulations) {
  // A participant from elsewhere (a recorder, a dashboard) joins the run's partition.
  const std::string partition = unique_partition("observer");
  dds::Bus bus(in_partition(partition, "test_observer"));
  dds::Reader<narrate_msgs::msg::Formulation, narrate_msgs::msg::FormulationPubSubType>
      formulations(bus, "/language/formulation", dds::TopicKind::Latched);
  dds::Reader<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType> plans(
      bus, "/language/plan", dds::TopicKind::Latched);
  dds::Reader<std_msgs::msg::String, std_msgs::msg::StringPubSubType> urdf(
      bus, "/robot_description", dds::TopicKind::Latched);
  dds::Reader<narrate_msgs::msg::CellDescription, narrate_msgs::msg::CellDescriptionPubSubType>
      cell(bus, "/robot/cell", dds::TopicKind::Latched);
  // At wall-clock speed for 6 s: a whole Stack episode takes under 3 s in lockstep, which can
  // end before a participant that joins as it starts has matched every writer.
  const std::string file = stack_launch_file("observed", "--real-time, --time-limit, '6'");
  auto run = std::async(std::launch::async, [&] {
    return testing::run_narrate("launch " + file + " --seed 5 --json --partition " + partition);
  });
  const auto plan = plans.wait_for([](const narrate_msgs::msg::Plan&) { return true; }, {},
                                   "the language participant", 120.0);
  ASSERT_TRUE(plan);
  EXPECT_EQ(plan->instruction(), "stack all cubes on top of the blue one");
  EXPECT_GT(plan->tasks().size(), 10u);
  const auto f = formulations.wait_for(
      [](const narrate_msgs::msg::Formulation& m) { return m.formulation_id() >= 2; }, {},
      "the language participant", 120.0);
  ASSERT_TRUE(f);
  EXPECT_FALSE(f->objective().empty());
  EXPECT_FALSE(f->task_text().empty());
  EXPECT_EQ(f->arms().size(), 1u);
  EXPECT_EQ(f->x0().size(), 1u);
  EXPECT_EQ(f->tick() % 50, 0u) << "it applies from an MPC tick on";
  // The robot side's description, latched: a participant that joins late still gets it.
  const auto d = cell.wait_for([](const narrate_msgs::msg::CellDescription&) { return true; }, {},
                               "the simulator", 30.0);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->source(), "sim");
  ASSERT_EQ(d->arms().size(), 1u);
  EXPECT_EQ(d->arms()[0].tool_link(), "panda_hand_tcp");
  EXPECT_EQ(d->arms()[0].joints().size(), 7u);
  const auto u =
      urdf.wait_for([](const std_msgs::msg::String&) { return true; }, {}, "the simulator", 30.0);
  ASSERT_TRUE(u);
  EXPECT_THAT(u->data(), HasSubstr("<joint name=\"world_to_panda_link0\" type=\"fixed\">"));
  // While the run goes: the OD answer's topic is read by the MPC participant (and this test),
  // never by the tracker, which reads the decisions.
  // A new participant's discovery of the run takes a while on a loaded machine: listed again
  // until it has seen the MPC's readers, a few times at most.
  std::map<std::string, std::vector<std::string>> readers;
  for (int attempt = 0; attempt < 5; ++attempt) {
    const CliRun list =
        testing::run_narrate("topic list --json --wait 1.5 --partition " + partition);
    ASSERT_EQ(list.code, 0) << list.err;
    readers.clear();
    for (const auto& t : json::parse(list.out))
      readers[t["name"].get<std::string>()] = t["readers"].get<std::vector<std::string>>();
    const auto& d = readers["/episode/decision"];
    if (std::count(d.begin(), d.end(), "narrate_mpc") &&
        std::count(d.begin(), d.end(), "narrate_tracker"))
      break;
  }
  EXPECT_THAT(readers["/language/formulation"], ::testing::Contains("narrate_mpc"));
  EXPECT_THAT(readers["/language/formulation"],
              ::testing::Not(::testing::Contains("narrate_tracker")));
  EXPECT_THAT(readers["/episode/decision"],
              ::testing::IsSupersetOf({"narrate_mpc", "narrate_tracker"}));
  EXPECT_EQ(run.get().code, 1);  // 6 s are too short for the whole stack
  std::remove(file.c_str());
}

TEST(Participants, TwoArmsRunAsParticipantsToo) {
  const CliRun m = testing::run_narrate(
      "launch " + kLaunch + "steak.yaml --seed 4 --json --partition " + unique_partition("steak"));
  const CliRun s = testing::run_narrate("run --task steak --seed 4 --json --quiet");
  ASSERT_NE(m.code, 2) << m.err;
  EXPECT_TRUE(same_episode(verdict_of(m.out), verdict_of(s.out)))
      << "launch exited " << m.code << ":\n"
      << m.err;
}

TEST(Participants, TheMpcIsTheOneCompilerAndItsCompileErrorComesBackToTheRevision) {
  // A plan whose second motion names a cube that is not there: over DDS the language
  // participant does not compile it, the MPC participant does and answers with the error, and
  // the executive sends it back for revision as in one process: the same Cd episode, to the bit.
  const std::string plan = ::testing::TempDir() + "bad_name_" + std::to_string(getpid()) + ".json";
  {
    std::ofstream f(plan);
    f << R"j({"tasks": [{"text": "open_gripper()"},
      {"text": "move above the red cube", "od": {"objective":
        "ca.norm_2(x - (red_cube.position + np.array([0, 0, 0.1])))**2"}},
      {"text": "move above the purple cube", "od": {"objective":
        "ca.norm_2(x - (purple_cube.position + np.array([0, 0, 0.1])))**2"}}]})j";
  }
  const std::string file = ::testing::TempDir() + "bad_name_" + std::to_string(getpid()) + ".yaml";
  {
    std::ofstream f(file);
    f << "nodes:\n"
         "  - {name: sim, node: sim, episode: true, args: [--task, stack]}\n"
         "  - {name: language, node: language, args: [--task, stack, --plan, '"
      << plan
      << "']}\n"
         "  - {name: mpc, node: mpc, args: [--task, stack]}\n"
         "  - {name: tracker, node: tracker, args: [--task, stack]}\n";
  }
  const CliRun m = testing::run_narrate("launch " + file + " --seed 3 --json --partition " +
                                        unique_partition("compile"));
  const CliRun s = testing::run_narrate("run --task stack --seed 3 --json --plan " + plan);
  std::remove(file.c_str());
  std::remove(plan.c_str());
  ASSERT_EQ(m.code, 1) << m.err;
  ASSERT_EQ(s.code, 1) << s.err;
  EXPECT_TRUE(same_episode(verdict_of(m.out), verdict_of(s.out)));
  ASSERT_TRUE(verdict_of(m.out));
  EXPECT_TRUE((*verdict_of(m.out))["code_failure"]);
  for (const std::string& out : {m.out, s.out}) {
    EXPECT_THAT(out, HasSubstr("formulation rejected, asking again: the formulation does not "
                               "compile: objective"));
    EXPECT_THAT(out, HasSubstr("purple_cube"));
  }
}

// Starts `narrate WORDS...` as its own process, its output into `log` and `log`.err; returns
// its pid.
pid_t spawn_narrate(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> argv = {NARRATE_BIN};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> c;
  for (auto& s : argv) c.push_back(s.data());
  c.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, (log + ".err").c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, NARRATE_BIN, &fa, nullptr, c.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

// Starts `narrate node KIND ...` as its own process; returns its pid.
pid_t spawn_node(std::vector<std::string> args, const std::string& log) {
  args.insert(args.begin(), "node");
  return spawn_narrate(args, log);
}

// Waits for `pid` to exit (a pidfd becomes readable then: no polling); returns its exit code
// (128 + signal when killed), or -1 when it was still running after `timeout_s` (it is killed).
int wait_exit(pid_t pid, double timeout_s) {
  int status = 0;
  const int fd = pidfd_open(pid, 0);
  if (fd < 0) return -2;
  pollfd p{fd, POLLIN, 0};
  const int ready = poll(&p, 1, static_cast<int>(timeout_s * 1000.0));
  close(fd);
  if (ready <= 0) kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  if (ready <= 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The four participants of a Stack episode as separate processes, logging to `dir`_KIND.log.
struct Episode {
  std::string dir;
  pid_t sim, language, mpc, tracker;
};

// Starts them; `under_way` tells whether the episode got going: the language participant
// reported its first sub-task done on /episode/status (read here by a participant of the test's
// own, so no log is polled).
struct Started {
  Episode episode;
  bool under_way = false;
  std::string why;  // when not
};

Started start_episode(const std::string& what, const std::vector<std::string>& sim_args = {}) {
  Started s;
  Episode& e = s.episode;
  e.dir = ::testing::TempDir() + "narrate_" + what + "_" + std::to_string(getpid());
  const std::string partition = unique_partition(what);
  dds::Bus bus(in_partition(partition, "test_watcher"));
  dds::Reader<narrate_msgs::msg::EpisodeStatus, narrate_msgs::msg::EpisodeStatusPubSubType>
      statuses(bus, "/episode/status", dds::TopicKind::Events);
  const std::vector<std::string> common = {"--task", "stack",       "--seed",
                                           "1",      "--partition", partition};
  auto with = [&](std::string kind, std::vector<std::string> extra = {}) {
    std::vector<std::string> a = {kind};
    a.insert(a.end(), common.begin(), common.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  std::vector<std::string> sim = {"--json"};
  sim.insert(sim.end(), sim_args.begin(), sim_args.end());
  e.sim = spawn_node(with("sim", sim), e.dir + "_sim.log");
  e.language = spawn_node(with("language"), e.dir + "_language.log");
  e.mpc = spawn_node(with("mpc"), e.dir + "_mpc.log");
  e.tracker = spawn_node(with("tracker"), e.dir + "_tracker.log");
  try {
    s.under_way = statuses
                      .wait_for(
                          [](const narrate_msgs::msg::EpisodeStatus& m) {
                            return m.source() == "language" && m.steps_done() >= 1;
                          },
                          {}, "the language participant", 90.0)
                      .has_value();
  } catch (const dds::PeerLost& lost) {
    s.why = lost.what();
  }
  return s;
}

// An episode whose participant `victim` was killed without a word once the episode was under
// way: what the simulator did then, for the caller to assert.
struct Vanished {
  Started started;
  bool victim_was_running = false;
  int sim_exit = -1;
  std::optional<json> verdict;  // the simulator's last stdout line
  std::string log(const std::string& name) const {
    return read_file(started.episode.dir + "_" + name);
  }
  // Every participant's log, each under its name: what a failure to start is read from.
  std::string logs() const {
    std::string all;
    for (const char* n : {"sim", "language", "mpc", "tracker"})
      all += std::string("--- ") + n + ":\n" + log(std::string(n) + ".log.err");
    return all;
  }
};

Vanished kill_once_under_way(const std::string& what, pid_t Episode::*victim,
                             const std::vector<std::string>& sim_args = {}) {
  Vanished v;
  v.started = start_episode(what, sim_args);
  const Episode& e = v.started.episode;
  const pid_t pid = e.*victim;
  v.victim_was_running = waitpid(pid, nullptr, WNOHANG) == 0;
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  v.sim_exit = wait_exit(e.sim, 60.0);
  v.verdict = verdict_of(read_file(e.dir + "_sim.log"));
  return v;
}

TEST(Participants, AVanishedMpcIsNoticedNamedAndTheArmsHold) {
  // Once the episode is under way the MPC dies without a word.
  const Vanished r = kill_once_under_way("vanish", &Episode::mpc);
  ASSERT_TRUE(r.started.under_way) << r.started.why << r.logs();
  ASSERT_TRUE(r.victim_was_running) << r.log("mpc.log.err");
  EXPECT_EQ(r.sim_exit, 3) << r.log("sim.log.err");
  ASSERT_TRUE(r.verdict) << r.log("sim.log");
  EXPECT_FALSE((*r.verdict)["success"]);
  EXPECT_THAT((*r.verdict)["reasons"][0].get<std::string>(), HasSubstr("MPC participant vanished"));
  // Whoever noticed first holds the arms: the tracker (waiting for a plan) or the language
  // participant (waiting for a solve; it then sends holding decisions).
  EXPECT_THAT(r.log("tracker.log.err") + r.log("language.log.err"),
              ::testing::AnyOf(HasSubstr("holding the arms"), HasSubstr("the arms hold")));
  for (pid_t p : {r.started.episode.language, r.started.episode.tracker})
    EXPECT_GE(wait_exit(p, 30.0), 0);
}

TEST(Participants, AVanishedTrackerIsNoticedByTheSimulatorWhichHoldsTheArms) {
  // The tracker answers most ticks from the middleware's thread of the simulator; when it dies
  // mid-motion the simulator notices within the lease, holds the arms itself and names it.
  const Vanished r = kill_once_under_way("vanish-tracker", &Episode::tracker);
  ASSERT_TRUE(r.started.under_way) << r.started.why << r.logs();
  ASSERT_TRUE(r.victim_was_running) << r.log("tracker.log.err");
  EXPECT_EQ(r.sim_exit, 3) << r.log("sim.log.err");
  ASSERT_TRUE(r.verdict) << r.log("sim.log");
  EXPECT_FALSE((*r.verdict)["success"]);
  EXPECT_THAT((*r.verdict)["reasons"][0].get<std::string>(),
              HasSubstr("tracker participant vanished"));
  EXPECT_THAT(r.log("sim.log.err"), HasSubstr("the arms hold"));
  for (pid_t p : {r.started.episode.language, r.started.episode.mpc})
    EXPECT_GE(wait_exit(p, 30.0), 0);
}

// True once a recorder in `partition` reads /clock and /episode/verdict (it subscribes to the run
// topics in that order): writers of the test see its readers, within 60 s.
// On its own clock the robot does not wait for a tracker that died: 20 cycles without a command
// and it stops with a reflex, as a Franka does, long before the tracker's lease runs out.
TEST(Participants, OnItsOwnClockARobotWhoseTrackerDiesStopsWithAReflex) {
  const Vanished r = kill_once_under_way("reflex", &Episode::tracker, {"--hardware"});
  ASSERT_TRUE(r.started.under_way) << r.started.why << r.logs();
  ASSERT_TRUE(r.victim_was_running) << r.log("tracker.log.err");
  EXPECT_EQ(r.sim_exit, 1) << "a reflex fails the task; no one vanished from the robot's view"
                           << r.log("sim.log.err");
  ASSERT_TRUE(r.verdict) << r.log("sim.log");
  EXPECT_FALSE((*r.verdict)["success"]);
  EXPECT_THAT((*r.verdict)["reasons"][0].get<std::string>(),
              HasSubstr("reflex: communication_constraints_violation: no new command for 20"));
  const json& h = (*r.verdict)["hardware"];
  EXPECT_EQ(h["reflexes"], 1);
  EXPECT_EQ(h["longest_miss"], 20);
  EXPECT_GT(h["answers"].get<long>(), 100) << "it ran on commands until the tracker died";
  for (pid_t p : {r.started.episode.language, r.started.episode.mpc})
    EXPECT_GE(wait_exit(p, 30.0), 0);
}

// The whole pipeline against the robot on its own clock, unchanged: the participants learn it
// from /robot/cell. Three seconds of Stack at 1x real time.
TEST(Participants, ThePipelineDrivesARobotOnItsOwnClockAndTheVerdictSaysHowItKeptUp) {
  const std::string file = stack_launch_file("hardware",
                                             "--hardware, --latency-ms, '1', --loss, '0.01', "
                                             "--time-limit, '3'");
  const CliRun m = testing::run_narrate("launch " + file + " --seed 2 --json --partition " +
                                        unique_partition("hardware"));
  std::remove(file.c_str());
  const auto v = verdict_of(m.out);
  ASSERT_TRUE(v) << m.err;
  EXPECT_EQ(m.code, 1) << "3 s are too short for the whole stack" << m.err;
  EXPECT_GE((*v)["steps_done"].get<int>(), 2) << "it got under way";
  EXPECT_GT((*v)["ee_distance_m"].get<double>(), 0.1);
  const json& h = (*v)["hardware"];
  ASSERT_TRUE(h.is_object()) << v->dump();
  EXPECT_EQ(h["cycles"], 3000) << "one cycle per physics tick of its 3 s";
  EXPECT_EQ(h["latency_ms"], 1.0);
  EXPECT_GT(h["answers"].get<long>(), 2500);
  EXPECT_GT(h["lost"].get<long>(), 0);
  EXPECT_EQ(h["bad_commands"], 0);
  EXPECT_GT(h["answer_ms_median"].get<double>(), 0.0);
  EXPECT_LE(h["answer_ms_median"].get<double>(), h["answer_ms_p99"].get<double>());
  EXPECT_LE(h["answer_ms_p99"].get<double>(), h["answer_ms_max"].get<double>());
}

// The mock robot in the simulator's place: the same language, MPC and tracker participants
// drive arms that move by their own dynamics, in lockstep or on their own clock.
TEST(Participants, TheUnchangedPipelineDrivesTheMockRobot) {
  for (const std::string robot_args : {"", ", --hardware"}) {
    SCOPED_TRACE("robot args: " + robot_args);
    const std::string file = ::testing::TempDir() + "mock_" + std::to_string(getpid()) + ".yaml";
    std::ofstream(file) << "nodes:\n"
                           "  - {name: robot, node: robot, episode: true,\n"
                           "     args: [--task, stack, --driver, mock, --time-limit, '30'"
                        << robot_args
                        << "]}\n"
                           "  - {name: language, node: language, args: [--task, stack, --plan, "
                        << NARRATE_SOURCE_DIR
                        << "/prompts/plans/mock_reach.json]}\n"
                           "  - {name: mpc, node: mpc, args: [--task, stack]}\n"
                           "  - {name: tracker, node: tracker, args: [--task, stack]}\n";
    const CliRun m =
        testing::run_narrate("launch " + file + " --json --partition " + unique_partition("mock"));
    std::remove(file.c_str());
    const auto v = verdict_of(m.out);
    ASSERT_TRUE(v) << m.err;
    EXPECT_EQ(m.code, 0) << m.err;
    EXPECT_TRUE((*v)["success"]) << v->dump();
    EXPECT_EQ((*v)["steps_done"], 7);
    EXPECT_TRUE((*v)["final_objects"].empty()) << "the mock knows no objects";
    EXPECT_LT((*v)["tracking_rms_mm"].get<double>(), 3.0);
    EXPECT_GT((*v)["ee_distance_m"].get<double>(), 0.5);
    EXPECT_EQ(v->contains("hardware"), !robot_args.empty());
  }
}

bool recorder_joined(const std::string& partition) {
  dds::Bus bus(in_partition(partition, "test_recorder_probe"));
  dds::Writer<narrate_msgs::msg::Clock, narrate_msgs::msg::ClockPubSubType> first(
      bus, "/clock", dds::TopicKind::Sampled);
  dds::Writer<narrate_msgs::msg::EpisodeStatus, narrate_msgs::msg::EpisodeStatusPubSubType> last(
      bus, "/episode/verdict", dds::TopicKind::Events);
  return first.wait_matched(1, 60.0) && last.wait_matched(1, 60.0);
}

TEST(Participants, ARecorderThatJoinedFirstKeepsTheRunAndDoesNotChangeIt) {
  // An observer's readers count among a writer's matched readers: a participant's "ready" must
  // not come true on the recorder's account (lockstep topics are transient local for this).
  const std::string partition = unique_partition("recorded");
  const std::string bag = ::testing::TempDir() + partition + ".bag";
  std::remove(bag.c_str());
  const pid_t recorder =
      spawn_narrate({"bag", "record", bag, "--partition", partition}, bag + ".log");
  // The premise: the recorder joined first. Its readers of the first and the last run topic it
  // subscribes to are matched by writers of the test's own, which leave before the run starts.
  ASSERT_TRUE(recorder_joined(partition)) << read_file(bag + ".log.err");
  const CliRun m = testing::run_narrate("launch " + kLaunch +
                                        "stack.yaml --seed 6 --json --partition " + partition);
  kill(recorder, SIGINT);  // it writes what came and ends
  EXPECT_EQ(wait_exit(recorder, 30.0), 0) << read_file(bag + ".log.err");
  ASSERT_EQ(m.code, 0) << m.err;
  const CliRun s = testing::run_narrate("run --task stack --seed 6 --json --quiet");
  EXPECT_TRUE(same_episode(verdict_of(m.out), verdict_of(s.out)));
  const CliRun info = testing::run_narrate("bag info " + bag + " --json");
  ASSERT_EQ(info.code, 0) << info.err;
  std::map<std::string, long> count;
  const json held = json::parse(info.out);
  for (const auto& t : held["topics"])
    count[t["name"].get<std::string>()] = t["messages"].get<long>();
  EXPECT_EQ(count["/episode/verdict"], 1);
  EXPECT_EQ(count["/language/plan"], 1);
  // Every MPC tick's decision (reliable): one per 50 ticks of the episode.
  ASSERT_TRUE(verdict_of(m.out));
  const double t_end = (*verdict_of(m.out))["time_s"].get<double>();
  EXPECT_GE(count["/episode/decision"], static_cast<long>(t_end / 0.05));
  EXPECT_GT(count["/tracker/command"], 1000);
  std::remove(bag.c_str());
}

TEST(Participants, APerceptionRunIsTheInProcessPerceptionRun) {
  // Cameras and perception as processes of their own, the plan made on /scene/estimated: the
  // estimate at an MPC tick comes from frames of that tick rendered from its truth and arms, as
  // in one process, so the episode is the same to the bit.
  const CliRun m = testing::run_narrate("launch " + kLaunch +
                                        "stack_perception.yaml --seed 2 --json --partition " +
                                        unique_partition("perception"));
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_THAT(m.out + m.err, HasSubstr("7 participants stopped cleanly"));
  const CliRun s = testing::run_narrate("run --task stack --perception --seed 2 --json --quiet");
  ASSERT_EQ(s.code, 0) << s.err;
  ASSERT_TRUE(verdict_of(s.out));
  EXPECT_EQ((*verdict_of(s.out))["perception"]["planned_on"], "estimated");  // the premise
  EXPECT_TRUE(same_episode(verdict_of(m.out), verdict_of(s.out)));
  EXPECT_TRUE((*verdict_of(m.out))["success"]);
  // The simulator judges the estimate the planner was told as the one-process run does, and the
  // perception participant reports its own figures: the same "perception", but for wall times.
  const json mp = verdict_of(m.out)->value("perception", json());
  const json sp = verdict_of(s.out)->value("perception", json());
  ASSERT_TRUE(mp.is_object()) << m.out;
  EXPECT_GT(sp["position_error_samples"].get<long>(), 100);
  for (const char* key :
       {"frames", "rejected_frames", "position_error_mm_median", "position_error_mm_max",
        "position_error_samples", "worst_object", "yaw_error_deg_median", "yaw_error_deg_max",
        "worst_yaw_object", "stale_waits", "calibration", "planned_on"})
    EXPECT_EQ(mp[key], sp[key]) << key;
  EXPECT_GT(mp["latency_ms_median"].get<double>(), 0.0);
}

// The data URL of the image the Task Planner's first request showed ("" when none).
std::string task_planner_image(const std::vector<testing::Received>& seen) {
  if (seen.empty()) return "";
  const json& messages = seen[0].body["messages"];
  for (const json& m : messages)
    if (m["content"].is_array())
      for (const json& part : m["content"])
        if (part["type"] == "image_url") return part["image_url"]["url"];
  return "";
}

// A fake OpenAI server's script for a short Stack: one motion, then its formulation.
void script_one_motion(testing::FakeOpenAiServer& server) {
  std::ifstream f(std::string(NARRATE_SOURCE_DIR) + "/tests/fixtures/od_above_blue.json");
  const std::string od((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  server.script(
      {{200, "", R"(["move the gripper 10 cm above the blue cube avoiding the other cubes"])"},
       {200, "", od}},
      /*repeat_last=*/true);
}

TEST(Participants, WithVisionTheLanguageParticipantShowsTheFrontCamerasFrame) {
  // --vision over DDS: the language participant reads the front camera participant's colour
  // image and shows the Task Planner the frame of tick 0, the image the one-process run shows.
  testing::FakeOpenAiServer multi_server, single_server;
  script_one_motion(multi_server);
  script_one_motion(single_server);
  const std::string llm =
      " --vision --llm openai --model fake-model --api-key-env "
      "NARRATE_TEST_NO_KEY --base-url ";
  const std::string file = ::testing::TempDir() + "vision_" + std::to_string(getpid()) + ".yaml";
  {
    std::ofstream f(file);
    f << "nodes:\n"
         "  - {name: sim, node: sim, episode: true, args: [--task, stack, --time-limit, '1']}\n"
         "  - {name: front, node: camera, args: [--task, stack, --name, front]}\n"
         "  - {name: side, node: camera, args: [--task, stack, --name, side]}\n"
         "  - {name: perception, node: perception, args: [--task, stack]}\n"
         "  - {name: language, node: language, args: [--task, stack, --scene, estimated, "
         "--vision, --llm, openai, --model, fake-model, --api-key-env, NARRATE_TEST_NO_KEY, "
         "--base-url, '"
      << multi_server.base_url()
      << "']}\n"
         "  - {name: mpc, node: mpc, args: [--task, stack, --scene, estimated]}\n"
         "  - {name: tracker, node: tracker, args: [--task, stack]}\n";
  }
  const CliRun m = testing::run_narrate("launch " + file + " --seed 2 --json --partition " +
                                        unique_partition("vision"));
  std::remove(file.c_str());
  const CliRun s = testing::run_narrate(
      "run --task stack --perception --seed 2 --time-limit 1 "
      "--json --quiet" +
      llm + single_server.base_url());
  ASSERT_EQ(s.code, 1) << s.err;  // one motion is no stack
  ASSERT_EQ(m.code, 1) << m.err;
  const std::string multi = task_planner_image(multi_server.received());
  const std::string single = task_planner_image(single_server.received());
  ASSERT_EQ(single.rfind("data:image/png;base64,", 0), 0u) << single.substr(0, 40);
  EXPECT_GT(single.size(), 100000u) << "a noisy camera image";
  EXPECT_TRUE(multi == single) << "the multi-process Task Planner saw another image ("
                               << multi.size() << " vs " << single.size() << " characters)";
  EXPECT_TRUE(same_episode(verdict_of(m.out), verdict_of(s.out)));
}

TEST(Participants, ACameraThatStopsMakesTheEstimatesStaleAndTheArmsHold) {
  // One camera, and it dies without a word once the episode is under way: perception leaves it
  // out, the estimates age past --stale-after and the executive holds, saying why.
  const std::string dir = ::testing::TempDir() + "narrate_camera_stops_" + std::to_string(getpid());
  const std::string partition = unique_partition("camera-stops");
  dds::Bus bus(in_partition(partition, "test_watcher"));
  dds::Reader<narrate_msgs::msg::EpisodeStatus, narrate_msgs::msg::EpisodeStatusPubSubType>
      statuses(bus, "/episode/status", dds::TopicKind::Events);
  const std::vector<std::string> common = {"--task", "stack",       "--seed",
                                           "1",      "--partition", partition};
  auto node = [&](const std::string& kind, const std::string& log, std::vector<std::string> extra) {
    std::vector<std::string> a = {kind};
    a.insert(a.end(), common.begin(), common.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return spawn_node(a, dir + "_" + log + ".log");
  };
  const pid_t sim = node("sim", "sim", {"--time-limit", "5"});
  const pid_t camera = node("camera", "camera", {"--name", "front"});
  const pid_t perception = node("perception", "perception", {"--cameras", "front"});
  const pid_t language = node("language", "language", {"--scene", "estimated"});
  const pid_t mpc = node("mpc", "mpc", {"--scene", "estimated"});
  const pid_t tracker = node("tracker", "tracker", {});
  const auto status_where =
      [&](const std::function<bool(const narrate_msgs::msg::EpisodeStatus&)>& what) {
        try {
          return statuses.wait_for(what, {}, "the language participant", 120.0).has_value();
        } catch (const dds::PeerLost&) {
          return false;
        }
      };
  const bool under_way = status_where([](const narrate_msgs::msg::EpisodeStatus& m) {
    return m.source() == "language" && m.steps_done() >= 1;
  });
  ASSERT_TRUE(under_way) << read_file(dir + "_sim.log.err")
                         << read_file(dir + "_perception.log.err");
  const bool camera_was_running = waitpid(camera, nullptr, WNOHANG) == 0;
  kill(camera, SIGKILL);
  waitpid(camera, nullptr, 0);
  std::string held;
  const bool holds = status_where([&](const narrate_msgs::msg::EpisodeStatus& m) {
    for (const auto& e : m.events())
      if (e.find("holding: the estimate of") != std::string::npos &&
          e.find("is stale") != std::string::npos)
        held = e;
    return !held.empty();
  });
  EXPECT_EQ(wait_exit(sim, 120.0), 1);  // the time limit ends it, the task undone
  for (pid_t p : {perception, language, mpc, tracker}) EXPECT_EQ(wait_exit(p, 30.0), 0);
  ASSERT_TRUE(camera_was_running) << read_file(dir + "_camera.log.err");
  EXPECT_TRUE(holds) << read_file(dir + "_sim.log");
  EXPECT_THAT(held, HasSubstr("not observed for"));
  EXPECT_THAT(read_file(dir + "_perception.log.err"),
              HasSubstr("camera front vanished (/camera/front/color/image_raw"));
  EXPECT_THAT(read_file(dir + "_perception.log.err"), HasSubstr("left out from now on"));
}

TEST(Participants, TheSimulatorWaitsForWhomTheParticipantsAwait) {
  // The language participant plans on the estimate and says it awaits perception; perception
  // never gets ready (its camera is not there): the simulator does not start, and names it.
  const std::string dir = ::testing::TempDir() + "narrate_awaits_" + std::to_string(getpid());
  const std::vector<std::string> common = {
      "--task",         "stack", "--seed", "1", "--partition", unique_partition("awaits"),
      "--join-timeout", "4"};
  auto node = [&](const std::string& kind, std::vector<std::string> extra) {
    std::vector<std::string> a = {kind};
    a.insert(a.end(), common.begin(), common.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return spawn_node(a, dir + "_" + kind + ".log");
  };
  const pid_t sim = node("sim", {});
  const pid_t others[] = {node("language", {"--scene", "estimated"}), node("mpc", {}),
                          node("tracker", {}), node("perception", {"--cameras", "front"})};
  EXPECT_EQ(wait_exit(sim, 60.0), 3);
  EXPECT_THAT(read_file(dir + "_sim.log.err"),
              HasSubstr("the episode did not start: no ready participants joined within 4 s "
                        "(lacking perception ready)"));
  for (pid_t p : others) EXPECT_GE(wait_exit(p, 60.0), 0);
  // It names what it lacked: the camera that never came.
  EXPECT_THAT(
      read_file(dir + "_perception.log.err"),
      HasSubstr("(lacking camera front ready; /camera/front/color/image_raw: 0 of 1 writers"));
}

// A robot side whose description cannot be used: the participant says what is wrong and where,
// waits for a usable one, and gives up with exit 2 when none comes (it never commanded the arms).
TEST(Participants, AParticipantRefusesAnUnusableCellDescriptionAndSaysWhy) {
  const std::string partition = unique_partition("bad_cell");
  dds::Bus bus(in_partition(partition, "test_robot"));
  dds::Writer<narrate_msgs::msg::CellDescription, narrate_msgs::msg::CellDescriptionPubSubType>
      writer(bus, "/robot/cell", dds::TopicKind::Latched);
  narrate_msgs::msg::CellDescription cell;
  cell.source("test_robot");
  cell.control_period(0.001);
  narrate_msgs::msg::ArmDescription arm;
  arm.model("franka");
  arm.urdf("<robot name='franka'>\n<link name='base'>\n</robot>");
  arm.tool_link("hand");
  cell.arms().push_back(arm);
  writer.write(cell);
  const CliRun r =
      testing::run_narrate("node tracker --task stack --join-timeout 3 --partition " + partition);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("/robot/cell: no usable cell description within 3"));
  EXPECT_THAT(r.err, HasSubstr("franka URDF:2: not well-formed XML"));  // <link> left open
  EXPECT_THAT(r.err, HasSubstr("waiting for a usable one, the arms hold"));
}

TEST(Participants, BadNodeFlagsAreExitTwo) {
  CliRun r = testing::run_narrate("node sim --task stak");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("stak"));
  r = testing::run_narrate("node mpc --task stack --domain 999");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--domain"));
  r = testing::run_narrate("node tracker --task stack --partition 'a*'");
  EXPECT_EQ(r.code, 2);
  r = testing::run_narrate("node dance --task stack");
  EXPECT_EQ(r.code, 2);
  r = testing::run_narrate("node language --task stack --scene guessed");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--scene"));
  r = testing::run_narrate("node perception --task stack --cameras front,,side");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--cameras"));
  r = testing::run_narrate("node camera --task stack");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--name"));
  r = testing::run_narrate("node sim --task stack --latency-ms 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("need --hardware"));
  r = testing::run_narrate("node sim --task stack --hardware --loss 1");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--loss must be in [0, 1)"));
  r = testing::run_narrate("node sim --task stack --hardware --jitter-ms -1");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--jitter-ms"));
  r = testing::run_narrate("node sim --task stack --hardware --video /tmp/never.mp4");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--video"));
  r = testing::run_narrate("node language --task stack --vision --plan " +
                           std::string(NARRATE_SOURCE_DIR) + "/prompts/plans/stack.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--vision"));
  r = testing::run_command("NARRATE_DDS_TRANSPORT=tcp " + std::string(NARRATE_BIN) +
                           " node mpc --task stack --join-timeout 1");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("NARRATE_DDS_TRANSPORT: \"tcp\""));
}

}  // namespace
}  // namespace narrate
