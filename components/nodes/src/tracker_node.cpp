// The tracker participant: the Trajectory Trackers of every arm, answering every physics tick's
// state with torques. It reads the decisions and the MPC's plans, never the formulations.

#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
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
using CommandsWriter = dds::Writer<msg::JointCommands, msg::JointCommandsPubSubType>;

// Every tick's state is answered in the middleware's thread as it arrives (one wake-up less per
// tick); an MPC tick's state goes to the participant's thread, which waits for the decision and
// the plan first. The simulator sends the next state before it has this answer (its step takes
// the previous one), so a state may come early: it waits its turn. One mutex keeps the threads
// apart.
class TrackerAnswers {
 public:
  TrackerAnswers(const Setup& s, episode::TrackingStage& tracking, CommandsWriter& commands)
      : s_(s),
        every_(static_cast<unsigned long long>(s.every)),
        tracking_(tracking),
        commands_(commands) {}

  // The middleware's thread: a state came.
  void on_state(const msg::RobotStates& st) {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      if (st.tick() < k_) {  // the simulator asks again: its command was lost
        if (const msg::JointCommands* a = answers_.find(st.tick())) {
          msg::JointCommands again = *a;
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

  // The participant's thread: applies the decision and the plan of every MPC tick, until the
  // episode ends. Throws PeerLost when the simulator vanishes or falls silent.
  void run(DecisionReader& decisions, TrajectoryReader& trajectories, const dds::PeerWatch& states,
           KeepWaiting& go, double timeout_s) {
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
                         std::to_string(timeout_s) + " s");
        continue;
      }
      if (!error_.empty()) throw InputError(error_);
      const msg::RobotStates st = *mpc_state_;
      lock.unlock();
      if (!plan_tick(st, decisions, trajectories, go, timeout_s)) return;
    }
  }

 private:
  // An MPC tick: the decision (and the plan, when the MPC solves) for it, then its answer.
  // False: told to stop while waiting.
  bool plan_tick(const msg::RobotStates& st, DecisionReader& decisions,
                 TrajectoryReader& trajectories, KeepWaiting& go, double timeout_s) {
    const unsigned long long tick = st.tick();
    std::optional<episode::Decision> d;
    std::optional<SceneState> scene;
    std::optional<mpc::MpcSolution> sol;
    std::string lost;
    try {
      const auto dm =
          decisions.wait_for(at_tick<msg::Decision>(tick), before_tick<msg::Decision>(tick),
                             "the language participant", timeout_s, go);
      if (!dm) return false;
      d = decision_from_msg(*dm);
      scene = scene_from_msg(*dm);
      if (d->solve) {
        const auto tm = trajectories.wait_for(at_tick<msg::Trajectory>(tick),
                                              before_tick<msg::Trajectory>(tick),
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
  void answer(const msg::RobotStates& st) {
    auto out = to_msg(k_, s_.names, tracking_.update(st.t(), from_msg(st, s_.names, s_.dofs)));
    out.finished(finished_);
    const auto& stats = tracking_.statistics();
    out.tracking_sq(stats.tracking_sq);
    out.tracking_samples(static_cast<uint32_t>(stats.tracking_samples));
    out.tracking_max(stats.tracking_max);
    set_fault(out, fault_);
    commands_.write(out);
    answers_.put(out);
    ++k_;
  }

  // Answers the states whose turn it is, up to an MPC tick's (with the mutex held).
  void answer_ready() {
    for (const msg::RobotStates* next = early_.find(k_); next && !mpc_state_ && error_.empty();
         next = early_.find(k_)) {
      const msg::RobotStates st = *next;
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
  unsigned long long k_ = 0;                   // the tick to answer next
  TwoTicks<msg::RobotStates> early_;           // states that came before their turn
  std::optional<msg::RobotStates> mpc_state_;  // an MPC tick's state, for the participant's thread
  TwoTicks<msg::JointCommands> answers_;       // the last two, sent again if asked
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
  TrackerAnswers answers(s, tracking, commands);
  dds::Subscription<msg::RobotStates, msg::RobotStatesPubSubType> states(
      bus, kStates, TopicKind::Stream, [&](const msg::RobotStates& st) { answers.on_state(st); });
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
    answers.run(decisions, trajectories, states, go, node.wait_timeout_s);
  } catch (const PeerLost& e) {
    spdlog::error("tracker: {}", e.what());
    return kNodeVanished;
  }
  return kNodeOk;
}

}  // namespace narrate::nodes
