#pragma once
// The simulator participant as the real arm it stands in for (`narrate node sim --hardware`),
// a state machine apart from the DDS wiring and the clock so that its rules are tested on their
// own (tests/nodes/test_sim_free_running.cpp).
//
// Every cycle (one physics tick of wall time) the robot applies the newest command that has come
// through the link since the last cycle, steps and publishes its next state; it never waits.
// A cycle with no new command applies the last one again and counts as missed; max_missed
// cycles in a row end in a reflex stop, as a Franka's communication_constraints_violation does:
// the arms hold, and the episode ends kFaultHold sim seconds later. The link holds each command
// back by latency +- jitter and drops a share of them (seeded: the same seed loses the same
// commands). The states:
//
//   Running  cycle(): newest command (or a miss) -> step -> publish; the reflex -> Holding;
//            the world over -> Over
//   Holding  cycle(): the arms held, step -> publish; kFaultHold later -> Over
//   any      stop() -> Over; a status with an error -> Over
//
// The caller serialises the calls (one mutex); nothing here allocates after construction.

#include <narrate_msgs/Episode.h>

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "narrate/nodes/nodes.hpp"
#include "narrate/runner/in_process.hpp"
#include "robot_side_port.hpp"

namespace narrate::nodes {

/// The robot side on its own clock: cycles, the link's delay and loss, Franka's missed-command
/// rule, and the figures the verdict reports.
class FreeRunningRobot {
 public:
  enum class State {
    Running,  ///< commands drive the arms
    Holding,  ///< a reflex or a fault: the arms hold until the episode ends
    Over,     ///< the episode ended
  };
  /// Wall seconds, from any fixed origin.
  using Clock = std::function<double()>;

  /// `every`: physics ticks per MPC tick; `period`: s per cycle; `seed`: the link's losses and
  /// jitter.
  FreeRunningRobot(RobotSidePort& port, int every, double period, const HardwareOptions& link,
                   std::uint64_t seed, Clock clock);

  State state() const { return state_; }
  /// The tick whose state is out (the next cycle steps from it).
  unsigned long long tick() const { return k_; }
  /// When the next cycle is due, in the clock's seconds.
  double next_cycle() const { return next_cycle_; }

  /// Publishes tick 0's state; the arms hold until the first command comes.
  void start();
  /// One cycle: the newest command through the link (or a miss), a step, the next state.
  void cycle();
  /// The middleware's thread: a command came; the link may lose it or hold it back.
  void command(const narrate_msgs::msg::JointCommands& c);
  /// The language participant's status, with its fault and its error (bad input: the end).
  void status(const std::string& fault, const std::string& error);
  /// The tracker or the language participant vanished: the arms hold, the episode ends.
  void peer_lost(const std::string& why);
  void stop();

  /// Why the arms hold ("" when nothing went wrong); a reflex's reason too.
  const std::string& fault() const { return fault_; }
  const std::string& bad_input() const { return bad_input_; }
  bool stopped() const { return stopped_; }
  bool plan_done() const { return plan_done_; }
  /// The arms hold for a reflex of the robot's own, not for a peer that vanished.
  bool reflexed() const { return figures_.reflexes > 0; }
  const narrate_msgs::msg::JointCommands& last_command() const { return last_; }
  /// The figures so far (the answer latencies' quantiles computed now).
  runner::HardwareFigures figures() const;
  /// Commands dropped because they did not fit the arms.
  long long bad_commands() const { return figures_.bad; }

  /// Sim seconds the arms hold after a reflex or a fault before the episode ends.
  static constexpr double kFaultHold = kRobotFaultHold;

 private:
  // A command on its way through the link, and when it arrives at the arm.
  struct InFlight {
    narrate_msgs::msg::JointCommands command;
    double due = 0.0;
  };
  // An arm's gripper command not yet given to the arm.
  struct GripperPending {
    bool set = false;
    double width = 0.0, force = 0.0;
  };
  static constexpr std::size_t kInFlight = 64;  // 64 ms of commands at 1 kHz
  static constexpr std::size_t kStamps = 1024;  // publication times of recent ticks
  static constexpr double kBin = 1e-5;          // answer latency histogram: 10 us bins ...
  static constexpr std::size_t kBins = 10000;   // ... up to 100 ms
  const narrate_msgs::msg::JointCommands* newest_arrived(double now);
  void apply_newest(double now);
  void miss();
  void hold(const std::string& why);
  void finish_cycle();
  void record_answer(double seconds);
  double uniform();

  RobotSidePort& port_;
  unsigned long long every_;
  double period_;
  HardwareOptions link_;
  std::uint64_t rng_;
  Clock clock_;
  State state_ = State::Running;
  unsigned long long k_ = 0;
  long long applied_ = -1;  // the tick whose answer the arms were last given
  long long run_ = 0;       // cycles in a row without a new command
  double next_cycle_ = 0.0;
  std::array<InFlight, kInFlight> in_flight_{};
  std::size_t in_flight_count_ = 0;
  std::array<double, kStamps> published_at_{};
  std::array<std::uint32_t, kBins + 1> answer_bins_{};
  double answer_max_ = 0.0;
  std::array<GripperPending, 2> gripper_{};
  narrate_msgs::msg::JointCommands taken_;  // the command this cycle applies
  narrate_msgs::msg::JointCommands last_;
  runner::HardwareFigures figures_;
  bool plan_done_ = false, stopped_ = false;
  std::string fault_, bad_input_;
  double fault_at_ = -1.0;
};

}  // namespace narrate::nodes
