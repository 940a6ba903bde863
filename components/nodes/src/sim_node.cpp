// The simulator participant: the Bullet world and the judge behind the lockstep loop
// (SimLockstep), wired to the run's topics.

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <iostream>
#include <mutex>
#include <thread>

#include "cell_frames.hpp"
#include "convert.hpp"
#include "description.hpp"
#include "narrate/core/error.hpp"
#include "narrate/nodes/nodes.hpp"
#include "narrate/nodes/topics.hpp"
#include "narrate/perception/cell_json.hpp"
#include "narrate/runner/episode_parts.hpp"
#include "narrate/runner/mock_cell.hpp"
#include "narrate/runner/verdict.hpp"
#include "narrate/stop_signal/stop_signal.hpp"
#include "perception_judge.hpp"
#include "ready.hpp"
#include "scene_setup.hpp"
#include "sim_free_running.hpp"
#include "sim_lockstep.hpp"

namespace narrate::nodes {
namespace {

using dds::PeerLost;
using dds::TopicKind;
using namespace topic;
using Clock = std::chrono::steady_clock;

// The world and the writers the lockstep loop drives.
class SimPort final : public SimLockstep::Port {
 public:
  SimPort(dds::Bus& bus, runner::RobotWorld& sim, const Setup& s, FramePublisher& viewers,
          const std::function<void(const std::string&)>& say)
      : sim_(sim),
        setup_(s),
        viewers_(viewers),
        say_(say),
        states_(bus, kStates, TopicKind::Stream),
        states_mpc_(bus, kStatesMpc, TopicKind::Lockstep),
        scenes_(bus, kScene, TopicKind::Lockstep),
        clock_(bus, kClock, TopicKind::Sampled) {}

  // The truth's readers are not counted: with --scene estimated only the cameras read it, and
  // a reader of it says it is ready only once it sees this writer (the topic is transient
  // local, so nothing written before is lost to it).
  void lacking(Lacking& l) const { l.readers_of(states_, 1).readers_of(states_mpc_, 1); }
  // Perception in the run: its estimate is scored against the truth (for the verdict only).
  void judge_perception(PerceptionJudge* judge) { judge_ = judge; }
  void publish(unsigned long long k, bool mpc_tick) override {
    std::vector<ObjectState> objects;
    if (mpc_tick) {
      objects = sim_.objects();
      auto sc = to_msg(k, objects);
      scenes_.write(sc);
      if (judge_) judge_->at_mpc_tick(k, sim_.time(), objects);
      narrate_msgs::msg::Clock c;
      c.tick(k);
      c.t(sim_.time());
      clock_.write(c);
    }
    prev_ = st_;
    const std::vector<episode::ArmInput> in = sim_.inputs();
    st_ = to_msg(k, sim_.time(), setup_.names, in);
    states_.write(st_);
    if (mpc_tick) states_mpc_.write(st_);
    // For viewers, after the loop's own samples; no one waits for them.
    viewers_.arms(k, sim_.time(), in);
    if (mpc_tick) viewers_.objects(sim_.time(), objects);
  }
  void publish_again(unsigned long long k) override {
    if (k > 0) states_.write(prev_);
    states_.write(st_);
  }
  void apply(const narrate_msgs::msg::JointCommands& c) override {
    sim_.apply(from_msg(c, setup_.dofs));
  }
  // Said the first time and every 1000th (a tracker gone wrong may send one every tick).
  void dropped(unsigned long long tick, const std::string& why) override {
    if (dropped_++ % 1000 != 0) return;
    const std::string what = "the answer to tick " + std::to_string(tick) + " dropped (" +
                             std::to_string(dropped_) + " so far): " + why;
    spdlog::warn("sim: t={:.3f} s: {}", sim_.time(), what);
    if (say_) say_(runner::progress_line(sim_.time(), what));
  }
  void hold_arms() override { sim_.hold_arms(); }
  void step() override { sim_.step(); }
  double time() const override { return sim_.time(); }
  bool over() const override { return sim_.over(); }
  void mark_finished() override { sim_.mark_finished(); }
  void fault(const std::string& what) override {
    spdlog::error("sim: {}; the arms hold", what);
    if (say_) say_(runner::progress_line(sim_.time(), what + "; the arms hold"));
  }

 private:
  runner::RobotWorld& sim_;
  const Setup& setup_;
  FramePublisher& viewers_;
  const std::function<void(const std::string&)>& say_;
  StatesWriter states_, states_mpc_;
  dds::Writer<narrate_msgs::msg::SceneSample, narrate_msgs::msg::SceneSamplePubSubType> scenes_;
  dds::Writer<narrate_msgs::msg::Clock, narrate_msgs::msg::ClockPubSubType> clock_;
  narrate_msgs::msg::RobotStates st_,
      prev_;  // the states of ticks k and k - 1, sent again when asked
  PerceptionJudge* judge_ = nullptr;
  long long dropped_ = 0;  // commands that did not fit the arms
};

// What the language participant reported, for the verdict.
struct LanguageReport {
  narrate_msgs::msg::EpisodeStatus last;
  std::vector<double> solve_times_ms;
};

// The loop's thread: runs the state machine until it is over. Commands arrive in the
// middleware's thread (SimLockstep::command), under the same mutex.
class SimLoop {
 public:
  SimLoop(SimLockstep& m, std::mutex& mutex, std::condition_variable& wake, StatusReader& statuses,
          const dds::PeerWatch& commands, const runner::RunOptions& options, double timeout_s)
      : m_(m),
        mutex_(mutex),
        wake_(wake),
        statuses_(statuses),
        commands_(commands),
        options_(options),
        timeout_(timeout_s) {}

  LanguageReport run() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (m_.state() != SimLockstep::State::Over) {
      switch (m_.state()) {
        case SimLockstep::State::Publish:
          m_.publish();
          break;
        case SimLockstep::State::AwaitStatus:
          await_status(lock);
          break;
        case SimLockstep::State::AwaitCommand:
          await_command(lock);
          break;
        case SimLockstep::State::Over:
          break;
      }
    }
    return std::move(report_);
  }

 private:
  void await_status(std::unique_lock<std::mutex>& lock) {
    const unsigned long long m = m_.status_tick();
    lock.unlock();  // a command that comes meanwhile waits its turn in the state machine
    std::optional<narrate_msgs::msg::EpisodeStatus> got;
    std::string lost;
    try {
      got = statuses_.wait_for(
          [m](const narrate_msgs::msg::EpisodeStatus& e) {
            return e.source() == "language" && e.tick() == m;
          },
          [m](const narrate_msgs::msg::EpisodeStatus& e) {
            return e.source() != "language" || e.tick() < m;
          },
          "the language participant", timeout_, [&] { return !stop_.requested(); });
    } catch (const PeerLost& e) {
      lost = e.what();
    }
    lock.lock();
    if (!lost.empty()) return m_.language_lost(lost);
    if (!got) return m_.stop();
    report_.last = *got;
    if (options_.progress)
      for (const auto& e : got->events()) options_.progress(e);
    report_.solve_times_ms.insert(report_.solve_times_ms.end(), got->solve_times_ms().begin(),
                                  got->solve_times_ms().end());
    m_.status(got->fault(), got->error());
  }

  // The command step k takes may be stepped here or, on plain ticks, in the middleware's thread,
  // which may go on through the plain ticks after it. The stream is best effort: when a command
  // is late the states it may answer are sent again.
  void await_command(std::unique_lock<std::mutex>& lock) {
    if (m_.take_command()) return;
    wake_.wait_for(lock, std::chrono::milliseconds(10));
    if (m_.state() != SimLockstep::State::AwaitCommand || m_.take_command()) return;
    const auto now = Clock::now();
    if (m_.tick() != progress_k_) progress_k_ = m_.tick(), progress_at_ = asked_at_ = now;
    if (stop_.requested()) return m_.stop();
    if (const std::string why = commands_.lost(); !why.empty())
      return m_.tracker_lost("the tracker participant vanished (" + std::string(kCommand) + ": " +
                             why + ")");
    if (now - progress_at_ > std::chrono::duration<double>(timeout_))
      return m_.tracker_lost("the tracker participant sent nothing on " + std::string(kCommand) +
                             " for " + dds::seconds_text(timeout_));
    if (now - asked_at_ > std::chrono::milliseconds(100)) {
      m_.late();
      asked_at_ = now;
    }
  }

  SimLockstep& m_;
  std::mutex& mutex_;
  std::condition_variable& wake_;
  StatusReader& statuses_;
  const dds::PeerWatch& commands_;
  const runner::RunOptions& options_;
  double timeout_;
  const StopSignal& stop_ = StopSignal::install();
  LanguageReport report_;
  unsigned long long progress_k_ = ~0ull;  // the tick the last progress was seen at
  Clock::time_point progress_at_, asked_at_;
};

// Whether the loop's fault is a reflex stop of the robot's own: only a robot on its own clock
// has one.
bool reflexed(const SimLockstep&) { return false; }
bool reflexed(const FreeRunningRobot& m) { return m.reflexed(); }

// The robot on its own clock: a cycle every physics tick of wall time, whether or not a command
// came (commands arrive in the middleware's thread, FreeRunningRobot::command, under the same
// mutex). At MPC ticks it takes the language participant's statuses that came and looks for
// peers that vanished; it never waits for them.
class FreeRunningLoop {
 public:
  FreeRunningLoop(FreeRunningRobot& robot, std::mutex& mutex, StatusReader& statuses,
                  const dds::PeerWatch& commands, const runner::RunOptions& options, int every)
      : robot_(robot),
        mutex_(mutex),
        statuses_(statuses),
        commands_(commands),
        options_(options),
        every_(static_cast<unsigned long long>(every)) {}

  LanguageReport run() {
    std::unique_lock<std::mutex> lock(mutex_);
    robot_.start();
    while (robot_.state() != FreeRunningRobot::State::Over) {
      const double due = robot_.next_cycle();
      lock.unlock();
      std::this_thread::sleep_until(Clock::time_point(
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(due))));
      lock.lock();
      robot_.cycle();
      if (robot_.tick() % every_ == 0) watch();
    }
    return std::move(report_);
  }

  /// The robot's clock: the steady clock's seconds.
  static double now() {
    return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
  }

 private:
  // An MPC tick (the mutex held): statuses that came, vanished peers, a stop.
  void watch() {
    while (auto st = statuses_.poll()) {
      if (st->source() != "language") continue;
      report_.last = *st;
      if (options_.progress)
        for (const auto& e : st->events()) options_.progress(e);
      report_.solve_times_ms.insert(report_.solve_times_ms.end(), st->solve_times_ms().begin(),
                                    st->solve_times_ms().end());
      robot_.status(st->fault(), st->error());
    }
    if (const std::string why = commands_.lost(); !why.empty())
      robot_.peer_lost("the tracker participant vanished (" + std::string(kCommand) + ": " + why +
                       ")");
    if (const std::string why = statuses_.lost(); !why.empty())
      robot_.peer_lost("the language participant vanished (" + std::string(kStatus) + ": " + why +
                       ")");
    if (stop_.requested()) robot_.stop();
  }

  FreeRunningRobot& robot_;
  std::mutex& mutex_;
  StatusReader& statuses_;
  const dds::PeerWatch& commands_;
  const runner::RunOptions& options_;
  unsigned long long every_;
  const StopSignal& stop_ = StopSignal::install();
  LanguageReport report_;
};

// The verdict of the episode the loop ran (SimLockstep or FreeRunningRobot), with what the
// language participant reported.
template <class Machine>
runner::RunResult verdict_of(const runner::RobotWorld& sim, const Machine& m,
                             const LanguageReport& lang) {
  const narrate_msgs::msg::EpisodeStatus& l = lang.last;
  runner::RunResult r = sim.result(l.code_failure(), m.plan_done());
  if (!m.plan_done() && !r.reasons.empty())
    r.reasons.back() += " at step " + std::to_string(l.steps_done() + 1);
  if (!l.query().empty()) r.query = l.query();
  r.designer = l.designer();
  r.plan.assign(l.plan().begin(), l.plan().end());
  r.steps_done = static_cast<int>(l.steps_done());
  r.steps_total = static_cast<int>(l.steps_total());
  const narrate_msgs::msg::JointCommands& last = m.last_command();
  r.statistics.tracking_sq = last.tracking_sq();
  r.statistics.tracking_samples = static_cast<int>(last.tracking_samples());
  r.statistics.tracking_max = last.tracking_max();
  r.bad_commands = m.bad_commands();
  r.statistics.mpc.solves = static_cast<int>(l.mpc_solves());
  r.statistics.mpc.holds = static_cast<int>(l.mpc_holds());
  for (double ms : lang.solve_times_ms) r.statistics.mpc.solve_times.push_back(ms * 1e-3);
  if (!m.fault().empty()) {
    r.success = false;
    r.reasons.insert(r.reasons.begin(),
                     reflexed(m) ? m.fault() : "participant vanished: " + m.fault());
  }
  if (m.stopped()) r.reasons.insert(r.reasons.begin(), "stopped");
  return r;
}

void print_verdict(const runner::RunOptions& options, const runner::RunResult& r) {
  std::cout << (r.success ? "SUCCESS" : "FAILED") << ": task " << options.task << ", seed "
            << options.seed << ", " << r.time_s << " s, end-effector path " << r.ee_distance_m
            << " m" << (r.collision ? ", collision" : "")
            << (r.code_failure ? ", code failure" : "") << "\n";
  if (r.bad_commands > 0)
    std::cout << "  " << r.bad_commands << " commands did not fit the arms (dropped)\n";
  for (const auto& reason : r.reasons) std::cout << "  " << reason << "\n";
}

// How the episode ended, whichever loop ran it.
struct EpisodeEnd {
  runner::RunResult result;
  unsigned long long tick = 0;
  std::string bad_input, fault;
  bool reflex = false;  ///< the fault is the robot's own reflex (exit 1, not 3)
};

template <class Machine>
EpisodeEnd end_of(const runner::RobotWorld& sim, const Machine& m, const LanguageReport& lang) {
  return {verdict_of(sim, m, lang), m.tick(), m.bad_input(), m.fault(), reflexed(m)};
}

// The robot side of an episode on `sim` (the simulator, the mock robot), described by `cell`;
// `judged`: the scene whose objects perception's estimate is scored against (the simulator's).
int run_robot_side(runner::RobotWorld& sim, episode::CellDescription cell,
                   const sim::SceneSpec* judged, const runner::RunOptions& options,
                   const NodeOptions& node, bool json) {
  cell.lockstep = !node.hardware.enabled;
  const Setup s = setup_of(cell, options);
  dds::Bus bus(bus_options(node, "sim"));
  const CellPublisher described(bus, cell);  // latched: every participant builds its arms on it
  // What perception looks for in the simulated cell (a real cell's is a file: --cell).
  std::optional<LatchedText> looked_for;
  if (judged)
    looked_for.emplace(bus, kPerceptionCell,
                       perception::perception_cell_json(runner::perception_cell_of(*judged)));
  // What viewers draw of the arms and objects, from the URDF on /robot_description.
  const CellFrames frames(cell_urdf(cell), cell);
  FramePublisher viewers(bus, frames, frame_ticks(cell.control_period));
  SimPort port(bus, sim, s, viewers, options.progress);
  StatusWriter verdicts(bus, kVerdict, TopicKind::Events);
  StatusReader statuses(bus, kStatus, TopicKind::Events);
  StatusReader ready(bus, kReady, TopicKind::Events);
  std::mutex mutex;
  std::condition_variable wake;
  std::optional<SimLockstep> lockstep;
  std::optional<FreeRunningRobot> free_running;
  if (node.hardware.enabled)
    free_running.emplace(port, s.every, s.tick, node.hardware, options.seed, &FreeRunningLoop::now);
  else
    lockstep.emplace(port, s.every, options.video_path.empty(),  // one thread renders a video
                     node.hardware.max_missed);
  dds::Subscription<narrate_msgs::msg::JointCommands, narrate_msgs::msg::JointCommandsPubSubType>
      commands(bus, kCommand, TopicKind::Stream, [&](const narrate_msgs::msg::JointCommands& c) {
        std::lock_guard<std::mutex> lock(mutex);
        if (free_running)
          free_running->command(c);
        else if (lockstep->command(c))
          wake.notify_one();
      });

  spdlog::info("{}: task {} seed {}, domain {} partition {}{}", cell.source, options.task,
               options.seed, node.domain, node.partition,
               node.hardware.enabled ? ", on its own clock" : "");
  // Everyone must be there before tick 0: volatile samples written earlier would be lost.
  std::map<std::string, std::vector<std::string>> participants;
  try {
    wait_for_peers(
        [&] {
          Lacking l;
          port.lacking(l);
          return l.writers_of(commands, 1).writers_of(statuses, 1);
        },
        node.join_timeout_s, "language and tracker participants");
    participants = await_ready(ready, node.join_timeout_s);
  } catch (const PeerLost& e) {
    std::cerr << "narrate: the episode did not start: " << e.what() << "\n";
    return kNodeVanished;
  }
  // Both of perception's topics are transient local: what it writes from tick 0 on reaches
  // readers made now.
  std::optional<PerceptionJudge> judge;
  if (judged && participants.count("perception"))
    port.judge_perception(&judge.emplace(bus, *judged));

  sim.start_clock();  // tick 0 (joining the domain took a while; it is not the episode's time)
  EpisodeEnd e;
  LanguageReport lang;
  if (free_running) {
    lang = FreeRunningLoop(*free_running, mutex, statuses, commands, options, s.every).run();
    std::lock_guard<std::mutex> lock(mutex);  // the middleware's thread drops commands from now on
    e = end_of(sim, *free_running, lang);
    e.result.hardware = free_running->figures();
  } else {
    lang = SimLoop(*lockstep, mutex, wake, statuses, commands, options, node.wait_timeout_s).run();
    std::lock_guard<std::mutex> lock(mutex);
    e = end_of(sim, *lockstep, lang);
  }
  runner::RunResult& r = e.result;
  if (judge) {
    r.perception = judge->figures(lang.last.tick(), node.wait_timeout_s,
                                  static_cast<long>(lang.last.stale_waits()));
    const auto& awaits = participants["language"];
    r.perception->planned_on_estimate =
        std::find(awaits.begin(), awaits.end(), "perception") != awaits.end();
  }
  const nlohmann::json verdict = runner::verdict_json(r, options.task, options.seed);
  narrate_msgs::msg::EpisodeStatus end;
  end.source("sim");
  end.tick(e.tick);
  end.t(sim.time());
  end.over(true);
  end.error(e.bad_input);
  end.verdict_json(verdict.dump());
  verdicts.write(end);
  verdicts.flush(1.0);
  if (!e.bad_input.empty()) {
    std::cerr << "narrate: " << e.bad_input << "\n";
    return kNodeBadInput;
  }
  if (options.progress) print_verdict(options, r);
  if (json) std::cout << verdict.dump() << "\n";
  std::cout << std::flush;
  if (!e.fault.empty() && !e.reflex) return kNodeVanished;
  return r.success ? kNodeOk : kNodeTaskFailed;
}

}  // namespace

int run_sim_node(const runner::RunOptions& options, const NodeOptions& node, bool json) {
  StopSignal::install().clear();
  runner::SimulatedEpisode sim(options);
  return run_robot_side(sim, runner::cell_description(sim.scene()), &sim.scene(), options, node,
                        json);
}

int run_robot_node(const runner::RunOptions& options, const NodeOptions& node, bool json,
                   const std::string& driver) {
  if (driver != "mock")
    throw InputError("--driver \"" + driver + "\": the robot drivers are: mock");
  StopSignal::install().clear();
  // The task's cell (its arms where the simulator puts them); none of its objects.
  const sim::SceneSpec scene = scene_of(options);
  episode::CellDescription cell = runner::cell_description(scene);
  cell.source = "mock";
  runner::MockCell robot(cell, options.time_limit > 0.0 ? options.time_limit : scene.time_limit,
                         options.settle_time);
  return run_robot_side(robot, cell, nullptr, options, node, json);
}

}  // namespace narrate::nodes
