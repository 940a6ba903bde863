#include "sim_free_running.hpp"

#include <algorithm>
#include <cmath>

#include "convert.hpp"
#include "narrate/core/error.hpp"

namespace narrate::nodes {

FreeRunningRobot::FreeRunningRobot(RobotSidePort& port, int every, double period,
                                   const HardwareOptions& link, std::uint64_t seed, Clock clock)
    : port_(port),
      every_(static_cast<unsigned long long>(every > 0 ? every : 1)),
      period_(period),
      link_(link),
      rng_(seed ^ 0x9e3779b97f4a7c15ull),
      clock_(std::move(clock)) {
  figures_.period_ms = period * 1e3;
  figures_.latency_ms = link.latency_ms;
  figures_.jitter_ms = link.jitter_ms;
  figures_.loss = link.loss;
  figures_.max_missed = link.max_missed;
  if (port_.over()) state_ = State::Over;
}

void FreeRunningRobot::start() {
  port_.hold_arms();  // until the first command comes
  port_.publish(0, true);
  published_at_[0] = clock_();
  next_cycle_ = published_at_[0] + period_;
}

void FreeRunningRobot::command(const narrate_msgs::msg::JointCommands& c) {
  if (state_ == State::Over) return;
  const double now = clock_();
  ++figures_.answers;
  if (c.tick() <= k_ && k_ - c.tick() < kStamps)
    record_answer(now - published_at_[c.tick() % kStamps]);
  // The gripper goes over its own reliable channel (the Franka Hand's is TCP, apart from the
  // 1 kHz torques): its command, the plan's end and a fault are kept even when the link loses
  // the torques or a newer command supersedes them.
  for (std::size_t a = 0; a < 2; ++a)
    if (c.gripper_set()[a]) {
      gripper_[a] = {true, c.gripper_width()[a], c.gripper_force()[a]};
    }
  plan_done_ = plan_done_ || c.finished();
  if (const std::string f = fault_of(c); !f.empty() && fault_.empty()) hold(f);
  if (link_.loss > 0.0 && uniform() < link_.loss) {
    ++figures_.lost;
    return;
  }
  double delay = link_.latency_ms * 1e-3;
  if (link_.jitter_ms > 0.0) delay += (2.0 * uniform() - 1.0) * link_.jitter_ms * 1e-3;
  if (in_flight_count_ == kInFlight) {  // the oldest gives way
    std::move(in_flight_.begin() + 1, in_flight_.end(), in_flight_.begin());
    --in_flight_count_;
  }
  in_flight_[in_flight_count_++] = {c, now + std::max(delay, 0.0)};
}

// The newest command (by the tick it answers) that has come through the link by `now`, newer
// than the last applied; the older ones that came are dropped. nullptr when none.
const narrate_msgs::msg::JointCommands* FreeRunningRobot::newest_arrived(double now) {
  std::size_t best = kInFlight;
  for (std::size_t i = 0; i < in_flight_count_; ++i)
    if (in_flight_[i].due <= now &&
        static_cast<long long>(in_flight_[i].command.tick()) > applied_ &&
        (best == kInFlight || in_flight_[i].command.tick() > in_flight_[best].command.tick()))
      best = i;
  if (best == kInFlight) return nullptr;
  taken_ = in_flight_[best].command;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < in_flight_count_; ++i)
    if (in_flight_[i].due > now && in_flight_[i].command.tick() > taken_.tick())
      in_flight_[kept++] = in_flight_[i];
  in_flight_count_ = kept;
  return &taken_;
}

void FreeRunningRobot::cycle() {
  if (state_ == State::Over) return;
  const double now = clock_();
  if (now > next_cycle_ + period_) ++figures_.overruns;
  next_cycle_ = std::max(next_cycle_ + period_, now);
  if (state_ == State::Running) apply_newest(now);
  port_.step();
  ++figures_.cycles;
  ++k_;
  if (plan_done_) port_.mark_finished();
  finish_cycle();
}

// Running: the newest command that came, with the gripper commands kept since the last one; a
// cycle without one is a miss, and max_missed of them in a row the reflex.
void FreeRunningRobot::apply_newest(double now) {
  const narrate_msgs::msg::JointCommands* c = newest_arrived(now);
  if (!c) return miss();
  narrate_msgs::msg::JointCommands& command = taken_;
  for (std::size_t a = 0; a < 2; ++a) {
    command.gripper_set()[a] = gripper_[a].set;
    command.gripper_width()[a] = gripper_[a].width;
    command.gripper_force()[a] = gripper_[a].force;
  }
  try {
    port_.apply(command);
  } catch (const InputError& e) {  // for other arms or joints than the description's
    ++figures_.bad;
    port_.dropped(c->tick(), e.what());
    return miss();
  }
  for (auto& g : gripper_) g.set = false;
  if (static_cast<long long>(c->tick()) < static_cast<long long>(k_)) ++figures_.late;
  applied_ = static_cast<long long>(c->tick());
  last_ = command;
  run_ = 0;
}

void FreeRunningRobot::miss() {
  if (applied_ < 0) return;  // not yet started: the arms hold until the first command
  ++figures_.missed;
  figures_.longest_miss = std::max(figures_.longest_miss, ++run_);
  if (run_ < link_.max_missed) return;  // the arm keeps the last torques
  ++figures_.reflexes;
  figures_.reflex = "communication_constraints_violation: no new command for " +
                    std::to_string(run_) + " cycles in a row";
  hold("reflex: " + figures_.reflex);
}

void FreeRunningRobot::hold(const std::string& why) {
  if (fault_.empty()) fault_ = why;
  if (state_ != State::Running) return;
  state_ = State::Holding;
  port_.hold_arms();
  port_.fault(fault_);
  fault_at_ = port_.time();
}

// After the step: the next state out, and whether the episode goes on.
void FreeRunningRobot::finish_cycle() {
  port_.publish(k_, k_ % every_ == 0);
  published_at_[k_ % kStamps] = clock_();
  if (port_.over() || (state_ == State::Holding && port_.time() - fault_at_ >= kFaultHold))
    state_ = State::Over;
}

void FreeRunningRobot::status(const std::string& fault, const std::string& error) {
  if (state_ == State::Over) return;
  if (!fault.empty()) hold(fault);
  if (!error.empty()) {
    bad_input_ = error;
    state_ = State::Over;
  }
}

void FreeRunningRobot::peer_lost(const std::string& why) {
  if (state_ != State::Over) hold(why);
}

void FreeRunningRobot::stop() {
  stopped_ = true;
  state_ = State::Over;
}

void FreeRunningRobot::record_answer(double seconds) {
  answer_max_ = std::max(answer_max_, seconds);
  const auto bin = static_cast<std::size_t>(std::clamp(seconds / kBin, 0.0, double(kBins)));
  ++answer_bins_[bin];
}

// Uniform in [0, 1), splitmix64.
double FreeRunningRobot::uniform() {
  std::uint64_t z = (rng_ += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

runner::HardwareFigures FreeRunningRobot::figures() const {
  runner::HardwareFigures f = figures_;
  long long n = 0;
  for (std::uint32_t c : answer_bins_) n += c;
  // The upper edge of the bin holding the quantile: never below the true value.
  auto quantile = [&](double q) {
    const auto want = static_cast<long long>(std::ceil(q * static_cast<double>(n)));
    long long seen = 0;
    for (std::size_t b = 0; b <= kBins; ++b)
      if ((seen += answer_bins_[b]) >= std::max(want, 1ll))
        return std::min(static_cast<double>(b + 1) * kBin, answer_max_) * 1e3;
    return answer_max_ * 1e3;
  };
  if (n > 0) {
    f.answer_ms_median = quantile(0.5);
    f.answer_ms_p99 = quantile(0.99);
    f.answer_ms_max = answer_max_ * 1e3;
  }
  return f;
}

}  // namespace narrate::nodes
