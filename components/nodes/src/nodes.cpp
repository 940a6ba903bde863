#include "narrate/nodes/nodes.hpp"

#include <narrate_msgs/EpisodePubSubTypes.h>
#include <narrate_msgs/FormulationPubSubTypes.h>
#include <narrate_msgs/TrajectoryPubSubTypes.h>
#include <spdlog/spdlog.h>

#include <array>
#include <cmath>
#include <condition_variable>
#include <iostream>
#include <mutex>
#include <set>
#include <thread>

#include "convert.hpp"
#include "narrate/core/error.hpp"
#include "narrate/dds/bus.hpp"
#include "narrate/nodes/topics.hpp"
#include "narrate/runner/episode_parts.hpp"
#include "narrate/runner/verdict.hpp"
#include "narrate/sim/scenes.hpp"
#include "narrate/stop_signal/stop_signal.hpp"

namespace narrate::nodes {
namespace {

using dds::PeerLost;
using dds::TopicKind;
using StatesReader = dds::Reader<msg::RobotStates, msg::RobotStatesPubSubType>;
using ScenesReader = dds::Reader<msg::SceneSample, msg::SceneSamplePubSubType>;
using DecisionReader = dds::Reader<msg::Decision, msg::DecisionPubSubType>;
using FormulationReader = dds::Reader<msg::Formulation, msg::FormulationPubSubType>;
using TrajectoryReader = dds::Reader<msg::Trajectory, msg::TrajectoryPubSubType>;
using CommandReader = dds::Reader<msg::JointCommands, msg::JointCommandsPubSubType>;
using StatusReader = dds::Reader<msg::EpisodeStatus, msg::EpisodeStatusPubSubType>;
using FeedbackReader = dds::Reader<msg::UserMessage, msg::UserMessagePubSubType>;

using namespace topic;  // the names of the run's topics (topics.hpp)

// Ctrl-C / SIGTERM (the launcher stops participants with SIGINT): the process's one handler.
bool stop_requested() { return StopSignal::install().requested(); }

void install_stop_handlers() { StopSignal::install().clear(); }

// What every participant derives from the task and the seed alone.
struct Setup {
  sim::SceneSpec scene;
  std::vector<episode::ArmSetup> arms;
  std::vector<std::string> names;
  std::vector<int> dofs;
  double tick = 0.001;
  int every = 50;
  mpc::MpcOptions mpc;
};

Setup setup_of(const runner::RunOptions& o) {
  Setup s;
  s.scene = sim::make_scene(sim::parse_task(o.task), o.seed);
  s.arms = runner::episode_arms(s.scene);
  for (const auto& a : s.arms) s.names.push_back(a.name), s.dofs.push_back(a.model.dof());
  s.tick = sim::WorldOptions{}.time_step;
  s.mpc = o.mpc;
  s.mpc.max_solve_time_s =
      std::max(s.mpc.max_solve_time_s, 5.0);  // lockstep: never wall-clock bound
  s.every = std::max(1, static_cast<int>(std::lround(s.mpc.dt / s.tick)));
  return s;
}

dds::BusOptions bus_options(const NodeOptions& n, const std::string& name) {
  dds::BusOptions b;
  b.domain = n.domain;
  b.partition = n.partition;
  b.name = "narrate_" + name;
  b.drop_stream_every = n.drop_stream_every;
  return b;
}

// Waits until `ready` holds (peers discovered and matched), or throws after the timeout.
void wait_until(const std::function<bool()>& ready, double timeout_s, const std::string& what) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!ready()) {
    if (stop_requested()) throw PeerLost("stopped while waiting for " + what);
    if (std::chrono::steady_clock::now() >= deadline)
      throw PeerLost("no " + what + " joined within " +
                     std::to_string(static_cast<int>(timeout_s)) + " s");
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

using ReadyWriter = dds::Writer<msg::EpisodeStatus, msg::EpisodeStatusPubSubType>;

// Tells the simulator that this participant's readers see their writers and its writers their
// readers. Discovery is not symmetric: a writer may see a reader before that reader sees the
// writer, and a volatile sample sent in between is lost to it. The simulator starts tick 0 only
// when every participant said so.
void announce_ready(ReadyWriter& ready, const std::string& who) {
  msg::EpisodeStatus r;
  r.source(who);
  ready.write(r);
}

// True once the simulator said the episode is over (drains what the reader queued).
bool sim_over(StatusReader& statuses) {
  bool over = false;
  while (auto s = statuses.poll())
    if (s->source() == "sim" && s->over()) over = true;
  return over;
}

template <class T>
std::function<bool(const T&)> at_tick(unsigned long long k) {
  return [k](const T& s) { return s.tick() == k; };
}
template <class T>
std::function<bool(const T&)> before_tick(unsigned long long k) {
  return [k](const T& s) { return s.tick() < k; };
}

// The samples of two consecutive ticks, by tick. The lockstep is never more than one tick
// ahead, so two slots hold all that can wait, without an allocation per tick.
template <class T>
class TwoTicks {
 public:
  void put(const T& sample) { slot_[sample.tick() % 2] = sample; }
  const T* find(unsigned long long tick) const {
    const auto& s = slot_[tick % 2];
    return s && s->tick() == tick ? &*s : nullptr;
  }
  void erase(unsigned long long tick) {
    if (find(tick)) slot_[tick % 2].reset();
  }

 private:
  std::array<std::optional<T>, 2> slot_;
};

// The last-line protocol of a participant that is told to stop: keep waiting unless stopped
// or the simulator ended the episode.
struct StopWatch {
  StatusReader& statuses;
  bool over = false;
  bool operator()() {
    if (stop_requested()) return false;
    if (!over) over = sim_over(statuses);
    return !over;
  }
};

}  // namespace

// ---- simulator -----------------------------------------------------------------------------

int run_sim_node(const runner::RunOptions& options, const NodeOptions& node, bool json) {
  install_stop_handlers();
  runner::SimulatedEpisode sim(options);
  const Setup s = setup_of(options);
  const auto every = static_cast<unsigned long long>(s.every);
  dds::Bus bus(bus_options(node, "sim"));
  dds::Writer<msg::RobotStates, msg::RobotStatesPubSubType> states(bus, kStates, TopicKind::Stream);
  dds::Writer<msg::RobotStates, msg::RobotStatesPubSubType> states_mpc(bus, kStatesMpc,
                                                                       TopicKind::Lockstep);
  dds::Writer<msg::SceneSample, msg::SceneSamplePubSubType> scenes(bus, kScene,
                                                                   TopicKind::Lockstep);
  dds::Writer<msg::Clock, msg::ClockPubSubType> clock(bus, kClock, TopicKind::Sampled);
  dds::Writer<msg::EpisodeStatus, msg::EpisodeStatusPubSubType> status(bus, kVerdict,
                                                                       TopicKind::Events);
  StatusReader statuses(bus, kStatus, TopicKind::Events);
  StatusReader ready(bus, kReady, TopicKind::Events);
  const auto say = [&](const std::string& l) {
    if (options.progress) options.progress(l);
  };

  // The episode's state. Step k takes the answer to the state of tick k - 1
  // (runner::command_tick_of_step): the simulator sends the state of tick k, and while the
  // tracker answers it, steps with the command it already has. On a plain tick (no MPC work at
  // it, nothing wrong) the command that comes is applied, stepped and followed by the next state
  // in the middleware's thread (one wake-up less per tick); everything else is this thread's. The
  // mutex keeps the two apart; `fast` says that the middleware's thread may finish the tick.
  std::mutex mutex;
  std::condition_variable wake;
  unsigned long long k = 0;   // the tick to step next
  long long applied = -1;     // the tick whose answer the arms were last given
  msg::RobotStates st, prev;  // the states of ticks k and k - 1, sent again when a command is late
  // Commands that came while this thread had the tick, or before the one the step needs was in
  // (that one was lost).
  TwoTicks<msg::JointCommands> pending;
  bool fast = false, handed = false, done = false, end_now = false;
  std::string bad_command;
  msg::JointCommands last_cmd;  // the last one applied
  bool tracker_alive = true, plan_done = false;
  std::string fault;
  double fault_at = -1.0;
  const bool fast_allowed = options.video_path.empty();  // rendering stays in one thread
  const auto due = [&] { return runner::command_tick_of_step(k); };  // whose answer step k takes
  // Tick k needs nothing but its command: no MPC tick at it, no language status for the answer.
  const auto plain = [&] { return k % every != 0 && due() % every != 0; };
  // The rest of tick k with the command `cmd` (none: the arms are held); false: end the episode.
  const auto finish = [&](const msg::JointCommands* cmd,
                          const std::vector<episode::ArmOutput>* out) {
    if (cmd) {
      sim.apply(*out);
      if (cmd != &last_cmd) last_cmd = *cmd;
      applied = static_cast<long long>(cmd->tick());
      plan_done = plan_done || cmd->finished();
      if (const std::string f = fault_of(*cmd); !f.empty() && fault.empty()) fault = f;
    }
    sim.step();
    ++k;
    if (plan_done) sim.mark_finished();
    if (!fault.empty()) {
      if (fault_at < 0.0) {
        fault_at = sim.time();
        spdlog::error("sim: {}; the arms hold", fault);
        say(runner::progress_line(sim.time(), fault + "; the arms hold"));
      }
      if (sim.time() - fault_at >= 0.5) return false;  // hold a moment, then end the episode
    }
    return true;
  };
  const auto send_state = [&] {
    prev = st;
    st = to_msg(k, sim.time(), s.names, sim.inputs());
    states.write(st);
  };
  dds::Subscription<msg::JointCommands, msg::JointCommandsPubSubType> commands(
      bus, kCommand, TopicKind::Stream, [&](const msg::JointCommands& c) {
        std::lock_guard<std::mutex> lock(mutex);
        // A repeat: one already applied, or older than the one the step needs.
        // (The tracker is never more than one tick ahead of the step.)
        if (done || c.tick() < due() || c.tick() > due() + 1 ||
            static_cast<long long>(c.tick()) <= applied)
          return;
        if (!fast || c.tick() != due()) {
          pending.put(c);
          wake.notify_one();
          return;
        }
        try {
          const auto out = from_msg(c, s.dofs);
          if (!finish(&c, &out)) {
            end_now = true;
          } else if (fault.empty() && !sim.over() && !stop_requested() && plain() &&
                     !pending.find(due())) {
            send_state();
            return;  // the next plain tick is under way
          }
        } catch (const std::exception& e) {  // a command that does not fit the arms
          bad_command = e.what();
        }
        fast = false;
        handed = true;
        wake.notify_one();
      });

  spdlog::info("sim: task {} seed {}, domain {} partition {}", options.task, options.seed,
               node.domain, node.partition);
  // Everyone must be there before tick 0: volatile samples written earlier would be lost.
  try {
    wait_until(
        [&] {
          return states.matched() >= 1 && states_mpc.matched() >= 1 && scenes.matched() >= 1 &&
                 commands.writers() >= 1 && statuses.writers() >= 1;
        },
        node.join_timeout_s, "language and tracker participants");
    std::set<std::string> seen;
    wait_until(
        [&] {
          while (auto r = ready.poll()) seen.insert(r->source());
          return seen.count("language") && seen.count("mpc") && seen.count("tracker");
        },
        node.join_timeout_s, "ready language, MPC and tracker participants");
  } catch (const PeerLost& e) {
    std::cerr << "narrate: the episode did not start: " << e.what() << "\n";
    return kNodeVanished;
  }

  sim.start_clock();  // tick 0 (joining the domain took a while; it is not the episode's time)
  const double timeout = node.wait_timeout_s;
  const auto keep_going = [] { return !stop_requested(); };
  msg::EpisodeStatus lang;  // the language participant's last report
  std::vector<double> solve_times;
  bool language_alive = true;
  std::string bad_input;
  std::unique_lock<std::mutex> lock(mutex);
  long long heard = -1;  // the last MPC tick whose language status was taken
  while (!sim.over() && !stop_requested()) {
    const double t = sim.time();
    if (k % every == 0) {
      auto sc = to_msg(k, sim.objects());
      scenes.write(sc);
      msg::Clock c;
      c.tick(k);
      c.t(t);
      clock.write(c);
    }
    send_state();
    if (k % every == 0) states_mpc.write(st);
    // The answer to an MPC tick's state comes after the language participant's status of that
    // tick (its events, faults and statistics), taken here in tick order.
    if (const unsigned long long m = due();
        m % every == 0 && static_cast<long long>(m) > heard && language_alive) {
      heard = static_cast<long long>(m);
      lock.unlock();  // a command that comes meanwhile waits in `pending`
      try {
        const auto got = statuses.wait_for(
            [m](const msg::EpisodeStatus& e) { return e.source() == "language" && e.tick() == m; },
            [m](const msg::EpisodeStatus& e) { return e.source() != "language" || e.tick() < m; },
            "the language participant", timeout, keep_going);
        lock.lock();
        if (!got) break;
        lang = *got;
        for (const auto& e : lang.events()) say(e);
        solve_times.insert(solve_times.end(), lang.solve_times_ms().begin(),
                           lang.solve_times_ms().end());
        if (!lang.fault().empty() && fault.empty()) fault = lang.fault();
        if (!lang.error().empty()) {
          bad_input = lang.error();
          break;
        }
      } catch (const PeerLost& e) {
        if (!lock.owns_lock()) lock.lock();
        language_alive = false;
        if (fault.empty()) fault = e.what();
      }
    }
    if (!tracker_alive) {
      if (!finish(nullptr, nullptr)) break;
      continue;
    }
    if (applied == static_cast<long long>(due())) {  // tick 1: tick 0's answer again
      const auto out = from_msg(last_cmd, s.dofs);
      if (!finish(&last_cmd, &out)) break;
      continue;
    }
    // Wait for the command step k takes: here, or (plain ticks) finished in the middleware's
    // thread, which may go on through the plain ticks after it. The stream is best effort: when
    // a command is late the states it may answer are sent again (the tracker answers a repeated
    // state with the command it already computed).
    std::string lost;
    bool stopped = false, ended = false;
    const auto have_command = [&] { return pending.find(due()) != nullptr; };
    if (!have_command()) {
      fast = fast_allowed && fault.empty();
      handed = false;
      auto progress_at = std::chrono::steady_clock::now(), asked_at = progress_at;
      unsigned long long progress_k = k;
      for (;;) {
        wake.wait_for(lock, std::chrono::milliseconds(10));
        if (handed || have_command() || !bad_command.empty()) break;
        const auto now = std::chrono::steady_clock::now();
        if (k != progress_k) progress_k = k, progress_at = asked_at = now;
        if (stop_requested()) {
          stopped = true;
          break;
        }
        if (const std::string why = commands.lost(); !why.empty()) {
          lost = "the tracker participant vanished (" + std::string(kCommand) + ": " + why + ")";
          break;
        }
        if (now - progress_at > std::chrono::duration<double>(timeout)) {
          lost = "the tracker participant sent nothing on " + std::string(kCommand) + " for " +
                 std::to_string(timeout) + " s";
          break;
        }
        if (now - asked_at > std::chrono::milliseconds(100)) {
          if (k > 0) states.write(prev);
          states.write(st);
          asked_at = now;
        }
      }
      fast = false;
      if (stopped || end_now) break;
      if (handed && bad_command.empty() && lost.empty()) continue;  // the next tick is this one's
    }
    if (lost.empty() && bad_command.empty() && have_command()) {
      const msg::JointCommands c = *pending.find(due());
      try {
        const auto out = from_msg(c, s.dofs);
        ended = !finish(&c, &out);
      } catch (const InputError& e) {
        bad_command = e.what();
      }
    }
    if (ended) break;
    if (!lost.empty() || !bad_command.empty()) {
      tracker_alive = false;
      if (fault.empty()) fault = lost.empty() ? "bad command: " + bad_command : lost;
      sim.hold_arms();  // no controller any more: the simulator's own hold
      if (!finish(nullptr, nullptr)) break;
    }
  }
  done = true;
  lock.unlock();

  runner::RunResult r = sim.result(lang.code_failure(), plan_done);
  if (!plan_done && !r.reasons.empty())
    r.reasons.back() += " at step " + std::to_string(lang.steps_done() + 1);
  if (!lang.query().empty()) r.query = lang.query();
  r.designer = lang.designer();
  r.plan.assign(lang.plan().begin(), lang.plan().end());
  r.steps_done = static_cast<int>(lang.steps_done());
  r.steps_total = static_cast<int>(lang.steps_total());
  r.statistics.tracking_sq = last_cmd.tracking_sq();
  r.statistics.tracking_samples = static_cast<int>(last_cmd.tracking_samples());
  r.statistics.tracking_max = last_cmd.tracking_max();
  r.statistics.mpc.solves = static_cast<int>(lang.mpc_solves());
  r.statistics.mpc.holds = static_cast<int>(lang.mpc_holds());
  for (double ms : solve_times) r.statistics.mpc.solve_times.push_back(ms * 1e-3);
  int code = r.success ? kNodeOk : kNodeTaskFailed;
  if (!fault.empty()) {
    r.success = false;
    r.reasons.insert(r.reasons.begin(), "participant vanished: " + fault);
    code = kNodeVanished;
  }
  if (stop_requested()) r.reasons.insert(r.reasons.begin(), "stopped");
  const nlohmann::json verdict = runner::verdict_json(r, options.task, options.seed);
  msg::EpisodeStatus end;
  end.source("sim");
  end.tick(k);
  end.t(sim.time());
  end.over(true);
  end.error(bad_input);
  end.verdict_json(verdict.dump());
  status.write(end);
  status.flush(1.0);
  if (!bad_input.empty()) {
    std::cerr << "narrate: " << bad_input << "\n";
    return kNodeBadInput;
  }
  if (options.progress) {
    std::cout << (r.success ? "SUCCESS" : "FAILED") << ": task " << options.task << ", seed "
              << options.seed << ", " << r.time_s << " s, end-effector path " << r.ee_distance_m
              << " m" << (r.collision ? ", collision" : "")
              << (r.code_failure ? ", code failure" : "") << "\n";
    for (const auto& reason : r.reasons) std::cout << "  " << reason << "\n";
  }
  if (json) std::cout << verdict.dump() << "\n";
  std::cout << std::flush;
  return code;
}

// ---- language + executive ------------------------------------------------------------------

int run_language_node(const runner::RunOptions& options, const NodeOptions& node) {
  install_stop_handlers();
  const Setup s = setup_of(options);
  std::vector<std::string> pending;  // progress lines for the next status
  runner::RunOptions o = options;
  o.progress = [&pending](const std::string& l) { pending.push_back(l); };
  episode::DecisionStage decision(s.arms, o.progression);
  episode::Executive& ex = decision.executive();
  runner::EpisodePlan plan(o, s.names, episode::CompiledBy::PlanningStage);

  dds::Bus bus(bus_options(node, "language"));
  StatesReader states(bus, kStatesMpc, TopicKind::Lockstep);
  ScenesReader scenes(bus, kScene, TopicKind::Lockstep);
  TrajectoryReader trajectories(bus, kTrajectory, TopicKind::Lockstep);
  StatusReader statuses(bus, kVerdict, TopicKind::Events);
  FeedbackReader feedback(bus, kFeedback, TopicKind::Events);
  dds::Writer<msg::Decision, msg::DecisionPubSubType> decisions(bus, kDecision,
                                                                TopicKind::Lockstep);
  dds::Writer<msg::EpisodeStatus, msg::EpisodeStatusPubSubType> status(bus, kStatus,
                                                                       TopicKind::Events);
  dds::Writer<msg::Plan, msg::PlanPubSubType> plans(bus, kPlan, TopicKind::Latched);
  dds::Writer<msg::Formulation, msg::FormulationPubSubType> formulations(bus, kFormulation,
                                                                         TopicKind::Lockstep);
  dds::Writer<msg::UserMessage, msg::UserMessagePubSubType> instructions(bus, kInstruction,
                                                                         TopicKind::Latched);
  ReadyWriter ready(bus, kReady, TopicKind::Events);
  StopWatch go{statuses};
  const double timeout = node.wait_timeout_s;
  try {
    wait_until(
        [&] {
          return decisions.matched() >= 2 && formulations.matched() >= 1 &&
                 trajectories.writers() >= 1 && states.writers() >= 1 && scenes.writers() >= 1 &&
                 status.matched() >= 1;
        },
        node.join_timeout_s, "simulator, MPC and tracker participants");
    announce_ready(ready, "language");
    const std::string query = options.query.empty() ? s.scene.query : options.query;
    std::optional<mpc::MpcSolution> last;
    int last_id = 0;
    bool expect = false;
    long long prev = -1;
    std::size_t solves_sent = 0, plan_sent = 0;
    bool planned = false;
    std::string mpc_fault;  // the MPC vanished: every decision from then on holds
    for (unsigned long long k = 0;; k += static_cast<unsigned long long>(s.every)) {
      const auto st =
          states.wait_for(at_tick<msg::RobotStates>(k), before_tick<msg::RobotStates>(k),
                          "the simulator", timeout, go);
      if (!st) break;
      const auto sc =
          scenes.wait_for(at_tick<msg::SceneSample>(k), before_tick<msg::SceneSample>(k),
                          "the simulator", timeout, go);
      if (!sc) break;
      const double t = st->t();
      const auto inputs = from_msg(*st, s.names, s.dofs);
      msg::EpisodeStatus out;
      out.source("language");
      out.tick(k);
      out.t(t);
      if (k == 0) {
        // The plan, for the scene as the executive sees it at the start.
        try {
          planned = plan.start(query, decision.observe(t, inputs, from_msg(*sc)), ex);
        } catch (
            const std::exception& e) {  // the backend failed, or the offline rules do not cover it
          out.error(e.what());
          out.events(pending);
          status.write(out);
          status.flush(1.0);
          return kNodeBadInput;
        }
        if (!planned) ex.set_plan({}, std::make_shared<episode::ScriptedDesigner>());
        msg::UserMessage instruction;
        instruction.to_task_planner(true);
        instruction.text(query);
        instructions.write(instruction);
      }
      last.reset();
      if (expect && mpc_fault.empty()) {
        try {
          const auto tr = trajectories.wait_for(
              at_tick<msg::Trajectory>(static_cast<unsigned long long>(prev)),
              before_tick<msg::Trajectory>(static_cast<unsigned long long>(prev)),
              "the MPC participant", timeout, go);
          if (!tr) break;
          last = from_msg(*tr);
        } catch (const PeerLost& e) {
          // Without the MPC nothing may move: keep the lockstep going with holding decisions and
          // say why, so the simulator names the participant that vanished.
          mpc_fault = e.what();
          spdlog::error("language: {}; the arms hold", mpc_fault);
        }
      }
      // Scripted feedback due since the last MPC tick, at the tick it is due (as in one process).
      for (long long j = prev + 1; j <= static_cast<long long>(k); ++j)
        plan.deliver_due(static_cast<double>(j) * s.tick, j % s.every == 0, decision.scene(), ex);
      while (auto m = feedback.poll())
        plan.deliver(t, runner::Feedback{t, m->to_task_planner(), m->text()}, decision.scene(), ex);
      const episode::Decision& d =
          decision.decide(t, inputs, from_msg(*sc), last ? &*last : nullptr, last_id);
      last_id = d.formulation_id;
      expect = d.solve;
      prev = static_cast<long long>(k);
      for (const auto& e : ex.take_events())
        pending.push_back(runner::progress_line(e.t, episode::describe(e, ex.steps_total())));
      out.events(pending);
      pending.clear();
      out.steps_done(static_cast<uint32_t>(ex.steps_done()));
      out.steps_total(static_cast<uint32_t>(ex.steps_total()));
      out.plan_finished(ex.finished());
      out.code_failure(ex.code_failure() || !planned);
      out.designer(plan.designer());
      out.query(query);
      out.plan(plan.plan());
      const auto& stats = ex.statistics();
      out.mpc_solves(static_cast<uint32_t>(stats.solves));
      out.mpc_holds(static_cast<uint32_t>(stats.holds));
      for (; solves_sent < stats.solve_times.size(); ++solves_sent)
        out.solve_times_ms().push_back(stats.solve_times[solves_sent] * 1e3);
      if (plan.plan().size() != plan_sent) {
        msg::Plan p;
        p.instruction(query);
        p.designer(plan.designer());
        p.tasks(plan.plan());
        plans.write(p);
        plan_sent = plan.plan().size();
      }
      episode::Decision sent = d;
      if (!mpc_fault.empty()) {
        sent.formulation.reset();
        sent.solve = false;
        sent.finished = true;
        for (auto& a : sent.arms) a.hold = true, a.reason = mpc_fault, a.gripper.reset();
        expect = false;
      }
      if (sent.formulation) {
        // For the MPC participant, which compiles it (and for observers).
        auto f = to_msg(k, t, *sent.formulation, s.names);
        formulations.write(f);
      }
      out.fault(mpc_fault);
      status.write(out);
      auto dm = to_msg(k, t, sent, decision.scene());
      decisions.write(dm);
    }
  } catch (const PeerLost& e) {
    spdlog::error("language: {}", e.what());
    return kNodeVanished;
  }
  return kNodeOk;
}

// ---- MPC -----------------------------------------------------------------------------------

namespace {

// The MPC's answer to a decision it could not take: the arms hold, the executive is told.
mpc::MpcSolution refused(unsigned long long tick, const std::string& why) {
  spdlog::error("mpc: tick {}: {}", tick, why);
  mpc::MpcSolution sol;
  sol.message = why;
  sol.status = mpc::SolveStatus::Failed;
  return sol;
}

// Plans at one decision: with its new formulation (waited for on /language/formulation and
// compiled here) when it has one. nullopt: no solve asked for, or the wait was told to stop (the
// next wait for a decision is told so too).
std::optional<mpc::MpcSolution> plan_at(const msg::Decision& m, const Setup& s,
                                        episode::PlanningStage& planning,
                                        FormulationReader& formulations, double timeout_s,
                                        StopWatch& go) {
  episode::Decision d = decision_from_msg(m);
  try {
    if (m.formulation_set()) {
      const auto f = formulations.wait_for(at_tick<msg::Formulation>(m.tick()),
                                           before_tick<msg::Formulation>(m.tick()),
                                           "the language participant", timeout_s, go);
      if (!f) return std::nullopt;
      if (f->formulation_id() != m.new_formulation_id())
        throw InputError("/language/formulation tick " + std::to_string(m.tick()) +
                         ": formulation " + std::to_string(f->formulation_id()) +
                         ", the decision applies " + std::to_string(m.new_formulation_id()));
      d.formulation = formulation_from_msg(*f, s.names);
    }
    return planning.plan(scene_from_msg(m), d);  // a compile error comes back as a hold
  } catch (const InputError& e) {
    if (!d.solve) return std::nullopt;
    return refused(m.tick(), e.what());
  }
}

}  // namespace

int run_mpc_node(const runner::RunOptions& options, const NodeOptions& node) {
  install_stop_handlers();
  const Setup s = setup_of(options);
  episode::PlanningStage planning(s.names, s.mpc);
  dds::Bus bus(bus_options(node, "mpc"));
  DecisionReader decisions(bus, kDecision, TopicKind::Lockstep);
  FormulationReader formulations(bus, kFormulation, TopicKind::Lockstep);
  StatusReader statuses(bus, kVerdict, TopicKind::Events);
  dds::Writer<msg::Trajectory, msg::TrajectoryPubSubType> trajectories(bus, kTrajectory,
                                                                       TopicKind::Lockstep);
  ReadyWriter ready(bus, kReady, TopicKind::Events);
  StopWatch go{statuses};
  try {
    wait_until(
        [&] {
          return trajectories.matched() >= 2 && decisions.writers() >= 1 &&
                 formulations.writers() >= 1;
        },
        node.join_timeout_s, "tracker and language participants");
    announce_ready(ready, "mpc");
    for (;;) {
      const auto m = decisions.wait_for([](const msg::Decision&) { return true; }, {},
                                        "the language participant", node.wait_timeout_s, go);
      if (!m) break;
      const auto sol = plan_at(*m, s, planning, formulations, node.wait_timeout_s, go);
      if (!sol || !m->solve()) continue;
      auto out = to_msg(m->tick(), static_cast<int>(m->formulation_id()), s.mpc.dt, s.names, *sol);
      trajectories.write(out);
    }
  } catch (const PeerLost& e) {
    spdlog::error("mpc: {}", e.what());
    return kNodeVanished;
  }
  return kNodeOk;
}

// ---- trackers ------------------------------------------------------------------------------

int run_tracker_node(const runner::RunOptions& options, const NodeOptions& node) {
  install_stop_handlers();
  const Setup s = setup_of(options);
  const auto every = static_cast<unsigned long long>(s.every);
  episode::TrackingStage tracking(s.arms);
  dds::Bus bus(bus_options(node, "tracker"));
  DecisionReader decisions(bus, kDecision, TopicKind::Lockstep);
  TrajectoryReader trajectories(bus, kTrajectory, TopicKind::Lockstep);
  StatusReader statuses(bus, kVerdict, TopicKind::Events);
  dds::Writer<msg::JointCommands, msg::JointCommandsPubSubType> commands(bus, kCommand,
                                                                         TopicKind::Stream);
  ReadyWriter ready(bus, kReady, TopicKind::Events);

  // Every tick's state is answered in the middleware's thread as it arrives (one wake-up less
  // per tick); an MPC tick's state goes to this thread, which waits for the decision and the
  // plan first. The simulator sends the next state before it has this answer (its step takes the
  // previous one), so a state may come early: it waits its turn. The mutex keeps the threads apart.
  std::mutex mutex;
  std::condition_variable wake;
  unsigned long long k = 0;                   // the tick to answer next
  TwoTicks<msg::RobotStates> early;           // states that came before their turn
  std::optional<msg::RobotStates> mpc_state;  // an MPC tick's state, for this thread
  TwoTicks<msg::JointCommands> answers;       // the last two, sent again if asked
  bool finished = false;
  std::string fault, error;
  const auto answer = [&](const msg::RobotStates& st) {  // with the mutex held
    auto out = to_msg(k, s.names, tracking.update(st.t(), from_msg(st, s.names, s.dofs)));
    out.finished(finished);
    const auto& stats = tracking.statistics();
    out.tracking_sq(stats.tracking_sq);
    out.tracking_samples(static_cast<uint32_t>(stats.tracking_samples));
    out.tracking_max(stats.tracking_max);
    set_fault(out, fault);
    commands.write(out);
    answers.put(out);
    ++k;
  };
  // Answers the states whose turn it is, up to an MPC tick's (with the mutex held).
  const auto answer_ready = [&] {
    for (const msg::RobotStates* next = early.find(k); next && !mpc_state && error.empty();
         next = early.find(k)) {
      const msg::RobotStates st = *next;
      early.erase(k);
      if (k % every == 0 && fault.empty()) {
        mpc_state = st;
        wake.notify_one();
      } else {
        answer(st);
      }
    }
  };
  dds::Subscription<msg::RobotStates, msg::RobotStatesPubSubType> states(
      bus, kStates, TopicKind::Stream, [&](const msg::RobotStates& st) {
        std::lock_guard<std::mutex> lock(mutex);
        try {
          if (st.tick() < k) {  // the simulator asks again: its command was lost
            if (const msg::JointCommands* a = answers.find(st.tick())) {
              msg::JointCommands again = *a;
              commands.write(again);
            }
          } else if (st.tick() <= k + 1) {
            early.put(st);
            answer_ready();
          }
        } catch (const std::exception& e) {  // a state that does not fit the arms, a DDS error
          error = e.what();
          wake.notify_one();
        }
      });
  StopWatch go{statuses};
  const double timeout = node.wait_timeout_s;
  try {
    wait_until(
        [&] {
          return commands.matched() >= 1 && states.writers() >= 1 && decisions.writers() >= 1 &&
                 trajectories.writers() >= 1;
        },
        node.join_timeout_s, "simulator, language and MPC participants");
    announce_ready(ready, "tracker");
    auto progress_at = std::chrono::steady_clock::now();
    unsigned long long progress_k = 0;
    for (;;) {
      std::unique_lock<std::mutex> lock(mutex);
      if (!wake.wait_for(lock, std::chrono::milliseconds(20),
                         [&] { return mpc_state || !error.empty(); })) {
        if (k != progress_k) progress_k = k, progress_at = std::chrono::steady_clock::now();
        lock.unlock();
        if (!go()) break;
        if (const std::string why = states.lost(); !why.empty())
          throw PeerLost("the simulator vanished (" + std::string(kStates) + ": " + why + ")");
        if (std::chrono::steady_clock::now() - progress_at > std::chrono::duration<double>(timeout))
          throw PeerLost("the simulator sent nothing on " + std::string(kStates) + " for " +
                         std::to_string(timeout) + " s");
        continue;
      }
      if (!error.empty()) throw InputError(error);
      const msg::RobotStates st = *mpc_state;
      const unsigned long long tick = k;
      lock.unlock();
      std::optional<episode::Decision> d;
      std::optional<SceneState> scene;
      std::optional<mpc::MpcSolution> sol;
      std::string lost;
      try {
        const auto dm =
            decisions.wait_for(at_tick<msg::Decision>(tick), before_tick<msg::Decision>(tick),
                               "the language participant", timeout, go);
        if (!dm) break;
        d = decision_from_msg(*dm);
        scene = scene_from_msg(*dm);
        if (d->solve) {
          const auto tm = trajectories.wait_for(at_tick<msg::Trajectory>(tick),
                                                before_tick<msg::Trajectory>(tick),
                                                "the MPC participant", timeout, go);
          if (!tm) break;
          sol = from_msg(*tm);
        }
      } catch (const PeerLost& e) {
        lost = e.what();
      }
      lock.lock();
      if (lost.empty()) {
        tracking.apply(st.t(), *d, *scene, sol ? &*sol : nullptr, s.mpc.dt);
        finished = d->finished;
      } else {
        fault = lost;
        tracking.hold_all(fault);
        spdlog::error("tracker: {}; holding the arms", fault);
      }
      mpc_state.reset();
      try {
        answer(st);
        answer_ready();  // the next state came while the plan was awaited
      } catch (const std::exception& e) {
        error = e.what();
      }
    }
  } catch (const PeerLost& e) {
    spdlog::error("tracker: {}", e.what());
    return kNodeVanished;
  }
  return kNodeOk;
}

}  // namespace narrate::nodes
