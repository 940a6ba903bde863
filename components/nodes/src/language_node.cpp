// The language participant: the executive (progression, retries), the Task Planner and the
// Optimization Designer (or a plan file), deciding at every MPC tick.

#include <narrate_msgs/VisualizationPubSubTypes.h>
#include <spdlog/spdlog.h>

#include "camera_io.hpp"
#include "convert.hpp"
#include "description.hpp"
#include "narrate/core/error.hpp"
#include "narrate/core/tasks.hpp"
#include "narrate/nodes/nodes.hpp"
#include "narrate/nodes/topics.hpp"
#include "narrate/runner/episode_plan.hpp"
#include "narrate/stop_signal/stop_signal.hpp"
#include "ready.hpp"
#include "viewer_msgs.hpp"
#include "waits.hpp"

namespace narrate::nodes {
namespace {

using dds::PeerLost;
using dds::TopicKind;
using namespace topic;

// The participant's readers and writers.
struct LanguageTopics {
  StatesReader states;
  ScenesReader scenes;
  TrajectoryReader trajectories;
  StatusReader verdicts;
  FeedbackReader feedback;
  dds::Writer<narrate_msgs::msg::Decision, narrate_msgs::msg::DecisionPubSubType> decisions;
  dds::Writer<narrate_msgs::msg::Formulation, narrate_msgs::msg::FormulationPubSubType>
      formulations;
  StatusWriter status;
  dds::Writer<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType> plans;
  dds::Writer<narrate_msgs::msg::UserMessage, narrate_msgs::msg::UserMessagePubSubType>
      instructions;
  ReadyWriter ready;
  // The objects of the scene it decides on, for viewers (the MPC draws its plan on the same
  // topic); no one waits for it.
  dds::Writer<visualization_msgs::msg::MarkerArray, visualization_msgs::msg::MarkerArrayPubSubType>
      markers;
  std::optional<ImageReader> front;  // the front camera's colour image (--vision)
  // `scene`: /scene/ground_truth, or /scene/estimated (perception's).
  LanguageTopics(dds::Bus& bus, const char* scene, bool vision)
      : states(bus, kStatesMpc, TopicKind::Lockstep),
        scenes(bus, scene, TopicKind::Lockstep),
        trajectories(bus, kTrajectory, TopicKind::Lockstep),
        verdicts(bus, kVerdict, TopicKind::Events),
        feedback(bus, kFeedback, TopicKind::Events),
        decisions(bus, kDecision, TopicKind::Lockstep),
        formulations(bus, kFormulation, TopicKind::Lockstep),
        status(bus, kStatus, TopicKind::Events),
        plans(bus, kPlan, TopicKind::Latched),
        instructions(bus, kInstruction, TopicKind::Latched),
        ready(bus, kReady, TopicKind::Events),
        markers(bus, kSceneMarkers, TopicKind::Latched) {
    if (vision) front.emplace(bus, camera_topics("front").color, TopicKind::Frames);
  }
  Lacking lacking() const {
    Lacking l;
    l.readers_of(decisions, 2)
        .readers_of(formulations, 1)
        .writers_of(trajectories, 1)
        .writers_of(states, 1)
        .writers_of(scenes, 1)
        .readers_of(status, 1);
    if (front) l.writers_of(*front, 1);
    return l;
  }
};

// The Task Planner's image with --vision: the front camera participant's newest frame taken
// before the request's tick (at the start, tick 0's), as the one-process run shows it.
class FrontView {
 public:
  FrontView(ImageReader& reader, const Setup& s, int frame_ticks, double timeout_s, KeepWaiting& go)
      : reader_(reader), tick_s_(s.tick), frame_ticks_(frame_ticks), timeout_(timeout_s), go_(go) {}

  language::ChatImage at(unsigned long long tick) {
    const auto every = static_cast<unsigned long long>(frame_ticks_);
    const unsigned long long frame = tick == 0 ? 0 : (tick - 1) / every * every;
    if (!image_ || frame_ != frame) {
      using sensor_msgs::msg::Image;
      const auto m =
          reader_.wait_for(stamped_at<Image>(frame, tick_s_), stamped_before<Image>(frame, tick_s_),
                           "camera front", timeout_, go_);
      if (!m) throw InputError("vision: stopped while waiting for the front camera's image");
      image_ = runner::chat_image_of(color_from_msg(*m, reader_.topic()));
      frame_ = frame;
    }
    return *image_;
  }

 private:
  ImageReader& reader_;
  double tick_s_;
  int frame_ticks_;
  double timeout_;
  KeepWaiting& go_;
  std::optional<language::ChatImage> image_;  // of frame_'s tick
  unsigned long long frame_ = 0;
};

// The executive's side of the lockstep: one decide() per MPC tick, in tick order.
class LanguageLoop {
 public:
  LanguageLoop(const runner::RunOptions& options, const Setup& s, LanguageTopics& io,
               double timeout_s, std::string scene_writer, std::string query)
      : s_(s),
        io_(io),
        timeout_(timeout_s),
        options_(with_progress(options)),
        decision_(s.arms, options.progression),
        plan_(options_, s.names, episode::CompiledBy::PlanningStage),
        query_(std::move(query)),
        go_(io.verdicts),
        scene_writer_(std::move(scene_writer)) {
    if (io.front) {
      front_.emplace(*io.front, s, runner::frame_ticks_of(options.perception, s.tick), timeout_s,
                     go_);
      plan_.set_view([this] { return front_->at(view_tick_); });
    }
  }

  // Runs until the simulator ends the episode; kNodeBadInput when no plan could be made.
  int run() {
    for (unsigned long long next = 0;;) {
      const auto st = newest_state(next);
      if (!st) return kNodeOk;
      const unsigned long long k = st->tick();
      next = k + static_cast<unsigned long long>(s_.every);
      const auto sc = io_.scenes.wait_for(at_tick<narrate_msgs::msg::SceneSample>(k),
                                          before_tick<narrate_msgs::msg::SceneSample>(k),
                                          scene_writer_, timeout_, go_);
      if (!sc) return kNodeOk;
      const auto inputs = from_msg(*st, s_.names, s_.dofs);
      if (k == 0 && !start(st->t(), inputs, from_msg(*sc))) return kNodeBadInput;
      if (!take_solution()) return kNodeOk;
      decide(k, st->t(), inputs, from_msg(*sc));
    }
  }

 private:
  runner::RunOptions with_progress(runner::RunOptions o) {
    o.progress = [this](const std::string& l) { pending_.push_back(l); };
    return o;
  }
  episode::Executive& ex() { return decision_.executive(); }

  // The state of MPC tick `k` or, when the robot runs on its own clock and this participant
  // fell behind, the newest MPC tick's that came (in lockstep no later one can have come).
  std::optional<narrate_msgs::msg::RobotStates> newest_state(unsigned long long k) {
    auto st = io_.states.wait_for(
        [k](const narrate_msgs::msg::RobotStates& s) { return s.tick() >= k; },
        before_tick<narrate_msgs::msg::RobotStates>(k), "the simulator", timeout_, go_);
    while (st)
      if (auto newer = io_.states.poll())
        st = std::move(newer);
      else
        break;
    return st;
  }

  // The plan, for the scene as the executive sees it at the start; false: the backend failed,
  // or the offline rules do not cover the query (told to the simulator).
  bool start(double t, const std::vector<episode::ArmInput>& inputs,
             std::vector<ObjectState> objects) {
    try {
      planned_ = plan_.start(query_, decision_.observe(t, inputs, std::move(objects)), ex());
    } catch (const std::exception& e) {
      narrate_msgs::msg::EpisodeStatus out;
      out.source("language");
      out.tick(0);
      out.t(t);
      out.error(e.what());
      out.events(pending_);
      io_.status.write(out);
      io_.status.flush(1.0);
      return false;
    }
    if (!planned_) ex().set_plan({}, std::make_shared<episode::ScriptedDesigner>());
    narrate_msgs::msg::UserMessage instruction;
    instruction.to_task_planner(true);
    instruction.text(query_);
    io_.instructions.write(instruction);
    return true;
  }

  // The MPC's answer to the previous decision; false: stopped while waiting.
  bool take_solution() {
    last_.reset();
    if (!expect_ || !mpc_fault_.empty()) return true;
    try {
      const auto tick = static_cast<unsigned long long>(prev_);
      const auto tr = io_.trajectories.wait_for(at_tick<narrate_msgs::msg::Trajectory>(tick),
                                                before_tick<narrate_msgs::msg::Trajectory>(tick),
                                                "the MPC participant", timeout_, go_);
      if (!tr) return false;
      last_ = from_msg(*tr);
    } catch (const PeerLost& e) {
      // Without the MPC nothing may move: keep the lockstep going with holding decisions and
      // say why, so the simulator names the participant that vanished.
      mpc_fault_ = e.what();
      spdlog::error("language: {}; the arms hold", mpc_fault_);
    }
    return true;
  }

  void decide(unsigned long long k, double t, const std::vector<episode::ArmInput>& inputs,
              std::vector<ObjectState> objects) {
    // Scripted feedback due since the last MPC tick, at the tick it is due (as in one process).
    for (long long j = prev_ + 1; j <= static_cast<long long>(k); ++j) {
      view_tick_ = static_cast<unsigned long long>(j);
      plan_.deliver_due(static_cast<double>(j) * s_.tick, j % s_.every == 0, decision_.scene(),
                        ex());
    }
    view_tick_ = k;
    while (auto m = io_.feedback.poll())
      plan_.deliver(t, runner::Feedback{t, m->to_task_planner(), m->text()}, decision_.scene(),
                    ex());
    const episode::Decision& d =
        decision_.decide(t, inputs, std::move(objects), last_ ? &*last_ : nullptr, last_id_);
    last_id_ = d.formulation_id;
    expect_ = d.solve;
    prev_ = static_cast<long long>(k);
    episode::Decision sent = d;
    if (!mpc_fault_.empty()) {
      sent.formulation.reset();
      sent.solve = false;
      sent.finished = true;
      for (auto& a : sent.arms) a.hold = true, a.reason = mpc_fault_, a.gripper.reset();
      expect_ = false;
    }
    publish_plan();
    if (sent.formulation) {
      // For the MPC participant, which compiles it (and for observers).
      auto f = to_msg(k, t, *sent.formulation, s_.names);
      io_.formulations.write(f);
    }
    report(k, t);
    auto dm = to_msg(k, t, sent, decision_.scene());
    io_.decisions.write(dm);
    auto drawn = objects_drawn_.next(object_markers(t, decision_.scene().objects));
    io_.markers.write(drawn);
  }

  // This tick's status: progress lines, steps, statistics (the simulator's verdict uses them).
  void report(unsigned long long k, double t) {
    for (const auto& e : ex().take_events()) {
      pending_.push_back(runner::progress_line(e.t, episode::describe(e, ex().steps_total())));
      stale_waits_ += runner::is_stale_wait(e);
    }
    narrate_msgs::msg::EpisodeStatus out;
    out.source("language");
    out.tick(k);
    out.t(t);
    out.events(pending_);
    pending_.clear();
    out.steps_done(static_cast<uint32_t>(ex().steps_done()));
    out.steps_total(static_cast<uint32_t>(ex().steps_total()));
    out.plan_finished(ex().finished());
    out.code_failure(ex().code_failure() || !planned_);
    out.designer(plan_.designer());
    out.query(query_);
    out.plan(plan_.plan());
    const auto& stats = ex().statistics();
    out.mpc_solves(static_cast<uint32_t>(stats.solves));
    out.mpc_holds(static_cast<uint32_t>(stats.holds));
    out.stale_waits(stale_waits_);
    for (; solves_sent_ < stats.solve_times.size(); ++solves_sent_)
      out.solve_times_ms().push_back(stats.solve_times[solves_sent_] * 1e3);
    out.fault(mpc_fault_);
    io_.status.write(out);
  }

  void publish_plan() {
    if (plan_.plan().size() == plan_sent_) return;
    narrate_msgs::msg::Plan p;
    p.instruction(query_);
    p.designer(plan_.designer());
    p.tasks(plan_.plan());
    io_.plans.write(p);
    plan_sent_ = plan_.plan().size();
  }

  const Setup& s_;
  LanguageTopics& io_;
  double timeout_;
  std::vector<std::string> pending_;  // progress lines for the next status
  runner::RunOptions options_;
  episode::DecisionStage decision_;
  runner::EpisodePlan plan_;
  std::string query_;
  KeepWaiting go_;
  std::string scene_writer_;  // who writes the scene it plans on
  bool planned_ = false;
  std::optional<mpc::MpcSolution> last_;
  int last_id_ = 0;
  bool expect_ = false;  // the MPC solves at the last decision's tick
  long long prev_ = -1;  // the last decision's tick
  std::size_t solves_sent_ = 0, plan_sent_ = 0;
  uint32_t stale_waits_ = 0;          // the arms held for a stale estimate, so far
  std::string mpc_fault_;             // the MPC vanished: every decision from then on holds
  std::optional<FrontView> front_;    // --vision
  unsigned long long view_tick_ = 0;  // the tick of the Task Planner's request being made
  MarkerUpdates objects_drawn_;       // the objects' markers last written
};

}  // namespace

int run_language_node(const runner::RunOptions& options, const NodeOptions& node) {
  StopSignal::install().clear();
  dds::Bus bus(bus_options(node, "language"));
  const Setup s = await_setup(bus, options, node.join_timeout_s, "language");
  // The task's own query unless one is given (the scene's objects come on the scene topic).
  const std::string query =
      options.query.empty() ? default_query(parse_task(options.task)) : options.query;
  const bool estimated = node.scene_estimated;
  LanguageTopics io(bus, estimated ? kEstimated : kScene, options.vision);
  try {
    std::string peers = estimated ? "simulator, perception, MPC and tracker participants"
                                  : "simulator, MPC and tracker participants";
    if (io.front) peers += " and the front camera";
    wait_for_peers([&] { return io.lacking(); }, node.join_timeout_s, peers);
    announce_ready(io.ready, "language",
                   estimated ? std::vector<std::string>{"perception"} : std::vector<std::string>{});
    return LanguageLoop(options, s, io, node.wait_timeout_s,
                        estimated ? "the perception participant" : "the simulator", query)
        .run();
  } catch (const PeerLost& e) {
    spdlog::error("language: {}", e.what());
    return kNodeVanished;
  }
}

}  // namespace narrate::nodes
