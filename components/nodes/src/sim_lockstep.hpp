#pragma once
// The simulator participant's lockstep loop (DESIGN §3) as a state machine, apart from the DDS
// wiring so that its transitions are tested on their own (tests/nodes/test_sim_lockstep.cpp).
//
// Step k takes the answer to the state of tick k - 1 (runner::command_tick_of_step): the
// simulator sends the state of tick k and, while the tracker answers it, steps with the command
// it already has. The states and their transitions:
//
//   Publish       publish(): tick k's state goes out (objects and clock at an MPC tick)
//                   -> AwaitStatus  when step k takes the answer to an MPC tick's state: the
//                                   language participant's status of that tick comes first
//                   -> (ready)      otherwise
//   AwaitStatus   status() / language_lost() -> (ready); a status with an error -> Over
//   (ready)       no tracker any more: step without a command -> Publish
//                 the command step k takes is here (tick 1 takes tick 0's again): step -> Publish
//                 otherwise -> AwaitCommand
//   AwaitCommand  command() / take_command(): step -> Publish; late(): states sent again;
//                 tracker_lost(): the simulator holds the arms, steps alone -> Publish
//   any           stop() -> Over; a step after which the world is over, or after which a fault
//                 has held the arms for 0.5 s of sim time -> Over
//
// A command that does not fit the arms (another arm or joint count, a non-finite or over-limit
// torque) is dropped and counted, and its step takes the last good command again, as a real arm
// does for a missed cycle; `max_bad` such commands in a row are a tracker gone wrong: the
// simulator holds the arms and the episode ends.
//
// A command that comes in AwaitCommand for a plain tick (no MPC work at it or at the tick it
// answers, nothing wrong) may be stepped in the thread it came in, which then sends the next
// plain tick's state and stays in AwaitCommand (one thread wake-up less per tick). Every other
// command waits for its turn. The caller serialises the calls (one mutex).

#include <narrate_msgs/Episode.h>

#include <string>

#include "robot_side_port.hpp"
#include "waits.hpp"

namespace narrate::nodes {

/// The simulator's lockstep loop: states, transitions, what it has stepped with.
class SimLockstep {
 public:
  enum class State {
    Publish,       ///< tick k's state is to go out
    AwaitStatus,   ///< waiting for the language participant's status of status_tick()
    AwaitCommand,  ///< waiting for the tracker's command of due()
    Over,          ///< the episode ended
  };

  /// What the loop drives (robot_side_port.hpp).
  using Port = RobotSidePort;

  /// `every`: physics ticks per MPC tick; `steps_on_arrival`: a plain tick's command may be
  /// stepped in the thread it comes in (not while a video is rendered: one thread renders).
  /// `max_bad`: commands in a row that do not fit the arms before the tracker is taken as gone.
  SimLockstep(Port& port, int every, bool steps_on_arrival, int max_bad);

  State state() const { return state_; }
  /// The tick to step next.
  unsigned long long tick() const { return k_; }
  /// Whose answer step k takes.
  unsigned long long due() const;
  /// AwaitStatus: the MPC tick whose language status is awaited.
  unsigned long long status_tick() const { return static_cast<unsigned long long>(heard_); }

  /// Publish: sends tick k's state.
  void publish();
  /// AwaitStatus: the language participant's status came, with its fault (a participant it
  /// depends on vanished) and its error (bad input: the episode ends).
  void status(const std::string& fault, const std::string& error);
  /// AwaitStatus: the language participant vanished; the arms hold and the episode ends.
  void language_lost(const std::string& why);
  /// Any state: a command came. A repeat, or one for a tick not yet due, is dropped. True when
  /// the loop's thread should look (it has work); false when nothing changed for it, or the
  /// command was stepped here and the next plain tick's state sent.
  bool command(const narrate_msgs::msg::JointCommands& c);
  /// AwaitCommand: steps with the due command when it is here; false when it must be waited for.
  bool take_command();
  /// AwaitCommand: the command is late; the states it may answer are sent again.
  void late();
  /// AwaitCommand: the tracker vanished or fell silent; the simulator holds the arms.
  void tracker_lost(const std::string& why);
  /// Any state: the participant was told to stop.
  void stop();

  /// Why the arms hold ("" when nothing went wrong).
  const std::string& fault() const { return fault_; }
  /// The language participant's error that ended the episode ("" when none).
  const std::string& bad_input() const { return bad_input_; }
  bool stopped() const { return stopped_; }
  /// The executive said the plan is done (carried by the tracker's commands).
  bool plan_done() const { return plan_done_; }
  /// Commands dropped because they did not fit the arms.
  long long bad_commands() const { return bad_; }
  /// The last command applied (its tracking figures are the episode's).
  const narrate_msgs::msg::JointCommands& last_command() const { return last_; }

  /// Sim seconds the arms hold after a fault before the episode ends.
  static constexpr double kFaultHold = kRobotFaultHold;

 private:
  void after_status();
  bool step_with(const narrate_msgs::msg::JointCommands& c);
  bool drop(const narrate_msgs::msg::JointCommands& c, const std::string& why);
  bool finish(const narrate_msgs::msg::JointCommands* c);
  void advance(bool go_on);
  void tracker_gone(const std::string& why);
  bool plain() const;
  bool may_step_here() const;

  Port& port_;
  unsigned long long every_;
  bool steps_on_arrival_;
  int max_bad_;
  long long bad_ = 0;  // commands dropped
  int bad_run_ = 0;    // of them in a row
  State state_ = State::Publish;
  unsigned long long k_ = 0;  // the tick to step next
  long long applied_ = -1;    // the tick whose answer the arms were last given
  long long heard_ = -1;      // the last MPC tick whose language status was taken
  TwoTicks<narrate_msgs::msg::JointCommands> pending_;  // commands that came before their turn
  narrate_msgs::msg::JointCommands last_;
  bool tracker_alive_ = true, language_alive_ = true;
  bool plan_done_ = false, stopped_ = false;
  std::string fault_, bad_input_;
  double fault_at_ = -1.0;  // sim s when the arms started holding for `fault_`
};

}  // namespace narrate::nodes
