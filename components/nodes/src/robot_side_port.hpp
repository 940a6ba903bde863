#pragma once
// What the robot side's loops drive, lockstep (sim_lockstep.hpp) or free-running
// (sim_free_running.hpp): the simulated world and the writers (runner::SimulatedEpisode and the
// DDS writers in the participant; fakes in the tests).

#include <narrate_msgs/Episode.h>

#include <string>

namespace narrate::nodes {

/// Sim seconds the arms hold after a fault (or a reflex) before either loop ends the episode.
inline constexpr double kRobotFaultHold = 0.5;

/// The world and the writers behind a robot side's loop.
class RobotSidePort {
 public:
  virtual ~RobotSidePort() = default;
  /// Sends tick k's joint states (at an MPC tick also the objects, the clock and the states
  /// for the planning side).
  virtual void publish(unsigned long long k, bool mpc_tick) = 0;
  /// Sends the states of ticks k - 1 (k > 0) and k again: the command they ask for is late.
  virtual void publish_again(unsigned long long k) = 0;
  /// Gives the arms a command's torques and gripper commands; throws InputError (nothing
  /// applied) when it does not fit them.
  virtual void apply(const narrate_msgs::msg::JointCommands& command) = 0;
  /// The command answering tick `tick` did not fit the arms (`why`) and was dropped.
  virtual void dropped(unsigned long long tick, const std::string& why) = 0;
  /// No controller any more: the simulator holds the arms itself.
  virtual void hold_arms() = 0;
  virtual void step() = 0;           ///< one physics tick
  virtual double time() const = 0;   ///< sim s
  virtual bool over() const = 0;     ///< the time limit, or settled after the plan
  virtual void mark_finished() = 0;  ///< the plan is done: the episode settles, then ends
  /// The arms hold for `what` from now on (told once).
  virtual void fault(const std::string& what) = 0;
};

}  // namespace narrate::nodes
