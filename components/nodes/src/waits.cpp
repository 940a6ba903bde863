#include "waits.hpp"

#include "narrate/stop_signal/stop_signal.hpp"

namespace narrate::nodes {

bool KeepWaiting::operator()() {
  if (StopSignal::install().requested()) return false;
  while (!*over_) {
    const auto s = verdicts_.poll();
    if (!s) break;
    *over_ = s->source() == "sim" && s->over();
  }
  return !*over_;
}

}  // namespace narrate::nodes
