// The tracker participant: the Trajectory Trackers of every arm, answering every physics tick's
// state with torques. It reads the decisions and the MPC's plans, never the formulations.

#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>

#include "convert.hpp"
#include "description.hpp"
#include "narrate/core/error.hpp"
#include "narrate/nodes/nodes.hpp"
#include "narrate/nodes/topics.hpp"
#include "narrate/stop_signal/stop_signal.hpp"
#include "ready.hpp"
#include "waits.hpp"

namespace narrate::nodes {
namespace {

using dds::PeerLost;
using dds::TopicKind;
using namespace topic;
using CommandsWriter =
    dds::Writer<narrate_msgs::msg::JointCommands, narrate_msgs::msg::JointCommandsPubSubType>;

// The command answering state `st` as tick `tick`'s: the trackers' torques, whether the plan is
// done, the tracking figures so far and the fault the arms hold for. Throws InputError for a
// state that does not fit the arms.
narrate_msgs::msg::JointCommands answer_of(unsigned long long tick,
                                           const narrate_msgs::msg::RobotStates& st, const Setup& s,
                                           episode::TrackingStage& tracking, bool finished,
                                           const std::string& fault) {
  auto out = to_msg(tick, s.names, tracking.update(st.t(), from_msg(st, s.names, s.dofs)));
  out.finished(finished);
  const auto& stats = tracking.statistics();
  out.tracking_sq(stats.tracking_sq);
  out.tracking_samples(static_cast<uint32_t>(stats.tracking_samples));
  out.tracking_max(stats.tracking_max);
  set_fault(out, fault);
  return out;
}

// How the participant answers the robot's states: in lockstep or on the robot's own clock.
class Answers {
 public:
  virtual ~Answers() = default;
  /// The middleware's thread: a state came. Never throws.
  virtual void on_state(const narrate_msgs::msg::RobotStates& st) = 0;
  /// The participant's thread: applies the decisions and the plans until the episode ends.
  /// Throws PeerLost when the simulator vanishes or falls silent, InputError for a state that
  /// does not fit the arms.
  virtual void run(DecisionReader& decisions, TrajectoryReader& trajectories,
                   const dds::PeerWatch& states, KeepWaiting& go, double timeout_s) = 0;
};

// Lockstep. Every tick's state is answered in the middleware's thread as it arrives (one wake-up
// less per tick); an MPC tick's state goes to the participant's thread, which waits for the
// decision and the plan first. The simulator sends the next state before it has this answer (its
// step takes the previous one), so a state may come early: it waits its turn. One mutex keeps the
// threads apart.
class LockstepAnswers final : public Answers {
 public:
  LockstepAnswers(const Setup& s, episode::TrackingStage& tracking, CommandsWriter& commands)
      : s_(s),
        every_(static_cast<unsigned long long>(s.every)),
        tracking_(tracking),
        commands_(commands) {}

  void on_state(const narrate_msgs::msg::RobotStates& st) override {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      if (st.tick() < k_) {  // the simulator asks again: its command was lost
        if (const narrate_msgs::msg::JointCommands* a = answers_.find(st.tick())) {
          narrate_msgs::msg::JointCommands again = *a;
          commands_.write(again);
        }
      } else if (st.tick() <= k_ + 1) {
        early_.put(st);
        answer_ready();
      }
    } catch (const std::exception& e) {  // a state that does not fit the arms, a DDS error
      error_ = e.what();
      wake_.notify_one();
    }
  }

  void run(DecisionReader& decisions, TrajectoryReader& trajectories, const dds::PeerWatch& states,
           KeepWaiting& go, double timeout_s) override {
    auto progress_at = std::chrono::steady_clock::now();
    unsigned long long progress_k = 0;
    for (;;) {
      std::unique_lock<std::mutex> lock(mutex_);
      if (!wake_.wait_for(lock, std::chrono::milliseconds(20),
                          [&] { return mpc_state_ || !error_.empty(); })) {
        if (k_ != progress_k) progress_k = k_, progress_at = std::chrono::steady_clock::now();
        lock.unlock();
        if (!go()) return;
        if (const std::string why = states.lost(); !why.empty())
          throw PeerLost("the simulator vanished (" + std::string(kStates) + ": " + why + ")");
        if (std::chrono::steady_clock::now() - progress_at >
            std::chrono::duration<double>(timeout_s))
          throw PeerLost("the simulator sent nothing on " + std::string(kStates) + " for " +
                         dds::seconds_text(timeout_s));
        continue;
      }
      if (!error_.empty()) throw InputError(error_);
      const narrate_msgs::msg::RobotStates st = *mpc_state_;
      lock.unlock();
      if (!plan_tick(st, decisions, trajectories, go, timeout_s)) return;
    }
  }

 private:
  // An MPC tick: the decision (and the plan, when the MPC solves) for it, then its answer.
  // False: told to stop while waiting.
  bool plan_tick(const narrate_msgs::msg::RobotStates& st, DecisionReader& decisions,
                 TrajectoryReader& trajectories, KeepWaiting& go, double timeout_s) {
    const unsigned long long tick = st.tick();
    std::optional<episode::Decision> d;
    std::optional<SceneState> scene;
    std::optional<mpc::MpcSolution> sol;
    std::string lost;
    try {
      const auto dm = decisions.wait_for(at_tick<narrate_msgs::msg::Decision>(tick),
                                         before_tick<narrate_msgs::msg::Decision>(tick),
                                         "the language participant", timeout_s, go);
      if (!dm) return false;
      d = decision_from_msg(*dm);
      scene = scene_from_msg(*dm);
      if (d->solve) {
        const auto tm = trajectories.wait_for(at_tick<narrate_msgs::msg::Trajectory>(tick),
                                              before_tick<narrate_msgs::msg::Trajectory>(tick),
                                              "the MPC participant", timeout_s, go);
        if (!tm) return false;
        sol = from_msg(*tm);
      }
    } catch (const PeerLost& e) {
      lost = e.what();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (lost.empty()) {
      tracking_.apply(st.t(), *d, *scene, sol ? &*sol : nullptr, s_.mpc.dt);
      finished_ = d->finished;
    } else {
      fault_ = lost;
      tracking_.hold_all(fault_);
      spdlog::error("tracker: {}; holding the arms", fault_);
    }
    mpc_state_.reset();
    try {
      answer(st);
      answer_ready();  // the next state came while the plan was awaited
    } catch (const std::exception& e) {
      error_ = e.what();
    }
    return true;
  }

  // Answers the state of tick k (with the mutex held).
  void answer(const narrate_msgs::msg::RobotStates& st) {
    auto out = answer_of(k_, st, s_, tracking_, finished_, fault_);
    commands_.write(out);
    answers_.put(out);
    ++k_;
  }

  // Answers the states whose turn it is, up to an MPC tick's (with the mutex held).
  void answer_ready() {
    for (const narrate_msgs::msg::RobotStates* next = early_.find(k_);
         next && !mpc_state_ && error_.empty(); next = early_.find(k_)) {
      const narrate_msgs::msg::RobotStates st = *next;
      early_.erase(k_);
      if (k_ % every_ == 0 && fault_.empty()) {
        mpc_state_ = st;
        wake_.notify_one();
      } else {
        answer(st);
      }
    }
  }

  const Setup& s_;
  unsigned long long every_;
  episode::TrackingStage& tracking_;
  CommandsWriter& commands_;
  std::mutex mutex_;
  std::condition_variable wake_;
  unsigned long long k_ = 0;                        // the tick to answer next
  TwoTicks<narrate_msgs::msg::RobotStates> early_;  // states that came before their turn
  std::optional<narrate_msgs::msg::RobotStates>
      mpc_state_;  // an MPC tick's state, for the participant's thread
  TwoTicks<narrate_msgs::msg::JointCommands> answers_;  // the last two, sent again if asked
  bool finished_ = false;
  std::string fault_, error_;
};

// On a robot that runs on its own clock. Every state is answered at once in the middleware's
// thread, with the plans applied so far; the participant's thread applies each decision, and
// its plan, when they come, from the time of the tick they were made at (a plan starts there,
// so one that comes late is tracked where it would be by now). A decision the participant is
// too slow for is skipped: the newest one counts.
class FreeRunningAnswers final : public Answers {
 public:
  FreeRunningAnswers(const Setup& s, episode::TrackingStage& tracking, CommandsWriter& commands)
      : s_(s), tracking_(tracking), commands_(commands) {}

  void on_state(const narrate_msgs::msg::RobotStates& st) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!error_.empty() || static_cast<long long>(st.tick()) <= answered_) return;
    try {
      auto out = answer_of(st.tick(), st, s_, tracking_, finished_, fault_);
      commands_.write(out);
      answered_ = static_cast<long long>(st.tick());
    } catch (const std::exception& e) {  // a state that does not fit the arms, a DDS error
      error_ = e.what();
    }
  }

  void run(DecisionReader& decisions, TrajectoryReader& trajectories, const dds::PeerWatch& states,
           KeepWaiting& go, double timeout_s) override {
    auto keep_going = [&] { return go() && states.lost().empty() && error().empty(); };
    for (unsigned long long next = 0;;) {
      std::optional<narrate_msgs::msg::Decision> dm;
      std::optional<narrate_msgs::msg::Trajectory> tm;
      try {
        dm = decisions.wait_for(
            [next](const narrate_msgs::msg::Decision& d) { return d.tick() >= next; }, {},
            "the language participant", timeout_s, keep_going);
        while (dm) {  // the newest that came
          auto newer = decisions.poll();
          if (!newer) break;
          dm = std::move(newer);
        }
        if (dm && dm->solve())
          tm = trajectories.wait_for(at_tick<narrate_msgs::msg::Trajectory>(dm->tick()),
                                     before_tick<narrate_msgs::msg::Trajectory>(dm->tick()),
                                     "the MPC participant", timeout_s, keep_going);
      } catch (const PeerLost& e) {
        hold(e.what());
        return wait_for_end(states, go, timeout_s);
      }
      if (!dm || (dm->solve() && !tm)) return ended(states);
      apply(*dm, tm ? &*tm : nullptr);
      next = dm->tick() + 1;
    }
  }

 private:
  std::string error() {
    std::lock_guard<std::mutex> lock(mutex_);
    return error_;
  }
  void apply(const narrate_msgs::msg::Decision& dm, const narrate_msgs::msg::Trajectory* tm) {
    const episode::Decision d = decision_from_msg(dm);
    const SceneState scene = scene_from_msg(dm);
    const std::optional<mpc::MpcSolution> sol =
        tm ? std::optional<mpc::MpcSolution>(from_msg(*tm)) : std::nullopt;
    std::lock_guard<std::mutex> lock(mutex_);
    tracking_.apply(dm.t(), d, scene, sol ? &*sol : nullptr, s_.mpc.dt);
    finished_ = d.finished;
  }
  void hold(const std::string& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    fault_ = why;
    tracking_.hold_all(fault_);
    spdlog::error("tracker: {}; holding the arms", fault_);
  }
  // Why the waits stopped: the episode's end (return), or a bad state or a vanished simulator.
  void ended(const dds::PeerWatch& states) {
    if (const std::string e = error(); !e.empty()) throw InputError(e);
    if (const std::string why = states.lost(); !why.empty())
      throw PeerLost("the simulator vanished (" + std::string(kStates) + ": " + why + ")");
  }
  // The arms hold; the states are still answered until the simulator ends the episode.
  void wait_for_end(const dds::PeerWatch& states, KeepWaiting& go, double timeout_s) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (go() && states.lost().empty() && error().empty() &&
           std::chrono::steady_clock::now() < until)
      states.wait_lost(0.02);
    ended(states);
  }

  const Setup& s_;
  episode::TrackingStage& tracking_;
  CommandsWriter& commands_;
  std::mutex mutex_;
  long long answered_ = -1;  // the newest tick answered
  bool finished_ = false;
  std::string fault_, error_;
};

}  // namespace

int run_tracker_node(const runner::RunOptions& options, const NodeOptions& node) {
  StopSignal::install().clear();
  dds::Bus bus(bus_options(node, "tracker"));
  const Setup s = await_setup(bus, options, node.join_timeout_s, "tracker");
  episode::TrackingStage tracking(s.arms);
  DecisionReader decisions(bus, kDecision, TopicKind::Lockstep);
  TrajectoryReader trajectories(bus, kTrajectory, TopicKind::Lockstep);
  StatusReader verdicts(bus, kVerdict, TopicKind::Events);
  CommandsWriter commands(bus, kCommand, TopicKind::Stream);
  ReadyWriter ready(bus, kReady, TopicKind::Events);
  std::unique_ptr<Answers> answers;
  if (s.lockstep)
    answers = std::make_unique<LockstepAnswers>(s, tracking, commands);
  else
    answers = std::make_unique<FreeRunningAnswers>(s, tracking, commands);
  dds::Subscription<narrate_msgs::msg::RobotStates, narrate_msgs::msg::RobotStatesPubSubType>
      states(bus, kStates, TopicKind::Stream,
             [&](const narrate_msgs::msg::RobotStates& st) { answers->on_state(st); });
  KeepWaiting go(verdicts);
  try {
    wait_for_peers(
        [&] {
          return Lacking()
              .readers_of(commands, 1)
              .writers_of(states, 1)
              .writers_of(decisions, 1)
              .writers_of(trajectories, 1);
        },
        node.join_timeout_s, "simulator, language and MPC participants");
    announce_ready(ready, "tracker");
    answers->run(decisions, trajectories, states, go, node.wait_timeout_s);
  } catch (const PeerLost& e) {
    spdlog::error("tracker: {}", e.what());
    return kNodeVanished;
  }
  return kNodeOk;
}

}  // namespace narrate::nodes
