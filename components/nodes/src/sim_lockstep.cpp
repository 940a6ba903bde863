#include "sim_lockstep.hpp"

#include "convert.hpp"
#include "narrate/core/error.hpp"
#include "narrate/runner/episode_parts.hpp"

namespace narrate::nodes {

SimLockstep::SimLockstep(Port& port, int every, bool steps_on_arrival, int max_bad)
    : port_(port),
      every_(static_cast<unsigned long long>(every > 0 ? every : 1)),
      steps_on_arrival_(steps_on_arrival),
      max_bad_(max_bad > 0 ? max_bad : 1) {
  if (port_.over()) state_ = State::Over;
}

unsigned long long SimLockstep::due() const { return runner::command_tick_of_step(k_); }

bool SimLockstep::plain() const { return k_ % every_ != 0 && due() % every_ != 0; }

bool SimLockstep::may_step_here() const { return steps_on_arrival_ && fault_.empty(); }

void SimLockstep::publish() {
  port_.publish(k_, k_ % every_ == 0);
  // The answer to an MPC tick's state comes after the language participant's status of that
  // tick (its events, faults and statistics), taken in tick order.
  if (const unsigned long long m = due();
      m % every_ == 0 && static_cast<long long>(m) > heard_ && language_alive_) {
    heard_ = static_cast<long long>(m);
    state_ = State::AwaitStatus;
    return;
  }
  after_status();
}

void SimLockstep::status(const std::string& fault, const std::string& error) {
  if (!fault.empty() && fault_.empty()) fault_ = fault;
  if (!error.empty()) {
    bad_input_ = error;
    state_ = State::Over;
    return;
  }
  after_status();
}

void SimLockstep::language_lost(const std::string& why) {
  language_alive_ = false;
  if (fault_.empty()) fault_ = why;
  after_status();
}

void SimLockstep::after_status() {
  if (!tracker_alive_) return advance(finish(nullptr));
  if (applied_ == static_cast<long long>(due())) {  // tick 1: tick 0's answer again
    step_with(last_);
    return;
  }
  state_ = State::AwaitCommand;
  take_command();
}

bool SimLockstep::command(const narrate_msgs::msg::JointCommands& c) {
  if (state_ == State::Over) return false;
  const unsigned long long d = due();
  // A repeat (applied already, or older than the one the step needs), or one the tracker cannot
  // have sent yet (it is never more than one tick ahead of the step).
  if (c.tick() < d || c.tick() > d + 1 || static_cast<long long>(c.tick()) <= applied_)
    return false;
  if (state_ != State::AwaitCommand || c.tick() != d || !may_step_here()) {
    pending_.put(c);
    return true;
  }
  if (!step_with(c)) return true;
  if (state_ == State::Publish && may_step_here() && plain() && !pending_.find(due())) {
    port_.publish(k_, false);  // the next plain tick is under way
    state_ = State::AwaitCommand;
    return false;
  }
  return true;
}

bool SimLockstep::take_command() {
  const narrate_msgs::msg::JointCommands* c = pending_.find(due());
  if (!c) return false;
  const narrate_msgs::msg::JointCommands command = *c;
  step_with(command);
  return true;
}

void SimLockstep::late() { port_.publish_again(k_); }

void SimLockstep::tracker_lost(const std::string& why) { tracker_gone(why); }

void SimLockstep::stop() {
  stopped_ = true;
  state_ = State::Over;
}

// Steps tick k with `c`; false when it does not fit the arms (dropped: see drop()).
bool SimLockstep::step_with(const narrate_msgs::msg::JointCommands& c) {
  try {
    advance(finish(&c));
    bad_run_ = 0;
    return true;
  } catch (const InputError& e) {
    return drop(c, e.what());
  }
}

// `c` did not fit the arms: counted, and tick k steps with the last good command (none yet: the
// arms stay held), or, the max_bad-th in a row, the tracker is taken as gone.
bool SimLockstep::drop(const narrate_msgs::msg::JointCommands& c, const std::string& why) {
  ++bad_;
  if (++bad_run_ >= max_bad_) {
    tracker_gone(std::to_string(bad_run_) +
                 " commands in a row did not fit the arms; the last: " + why);
    return false;
  }
  port_.dropped(c.tick(), why);
  const long long answered = static_cast<long long>(c.tick());
  advance(finish(applied_ >= 0 ? &last_ : nullptr));
  applied_ = answered;  // answered, if unusably: the next step waits for the next answer
  return false;
}

// The rest of tick k with the command `c` (none: the arms are held); false: end the episode.
bool SimLockstep::finish(const narrate_msgs::msg::JointCommands* c) {
  if (c) {
    port_.apply(*c);  // throws before anything changed when it does not fit
    if (c != &last_) last_ = *c;
    applied_ = static_cast<long long>(c->tick());
    plan_done_ = plan_done_ || c->finished();
    if (const std::string f = fault_of(*c); !f.empty() && fault_.empty()) fault_ = f;
  }
  port_.step();
  ++k_;
  if (plan_done_) port_.mark_finished();
  if (fault_.empty()) return true;
  if (fault_at_ < 0.0) {
    fault_at_ = port_.time();
    port_.fault(fault_);
  }
  return port_.time() - fault_at_ < kFaultHold;  // hold a moment, then end the episode
}

void SimLockstep::advance(bool go_on) {
  state_ = go_on && !port_.over() ? State::Publish : State::Over;
}

void SimLockstep::tracker_gone(const std::string& why) {
  tracker_alive_ = false;
  if (fault_.empty()) fault_ = why;
  port_.hold_arms();
  advance(finish(nullptr));
}

}  // namespace narrate::nodes
