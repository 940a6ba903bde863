#pragma once
// The waits of the lockstep participants: which tick's sample a wait takes, the two-tick buffer
// of the 1 kHz streams, and the end of the episode as the simulator announces it.

#include <array>
#include <functional>
#include <memory>
#include <optional>

#include "setup.hpp"

namespace narrate::nodes {

/// For Reader::wait_for: the sample of tick k ...
template <class T>
std::function<bool(const T&)> at_tick(unsigned long long k) {
  return [k](const T& s) { return s.tick() == k; };
}
/// ... and the older ones it drops.
template <class T>
std::function<bool(const T&)> before_tick(unsigned long long k) {
  return [k](const T& s) { return s.tick() < k; };
}

/// The samples of two consecutive ticks, by tick. The lockstep is never more than one tick
/// ahead, so two slots hold all that can wait, without an allocation per tick.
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

/// The keep-going test of a participant's waits: false once a stop was requested (SIGINT,
/// SIGTERM) or the simulator ended the episode on /episode/verdict. Copies (a wait takes it as
/// a std::function) share what was learnt: the verdict is read once, by whichever copy polls.
class KeepWaiting {
 public:
  explicit KeepWaiting(StatusReader& verdicts)
      : verdicts_(verdicts), over_(std::make_shared<bool>(false)) {}
  bool operator()();

 private:
  StatusReader& verdicts_;
  std::shared_ptr<bool> over_;
};

}  // namespace narrate::nodes
