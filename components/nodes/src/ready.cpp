#include "ready.hpp"

#include <chrono>
#include <set>

#include "narrate/stop_signal/stop_signal.hpp"

namespace narrate::nodes {

void wait_for_peers(const std::function<bool()>& matched, double timeout_s,
                    const std::string& who) {
  const StopSignal& stop = StopSignal::install();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!matched()) {
    // Matching is told by the middleware's listeners, which cannot wake us: look every 5 ms
    // (or at once on a stop request).
    if (stop.wait_for(0.005)) throw dds::PeerLost("stopped while waiting for " + who);
    if (std::chrono::steady_clock::now() >= deadline)
      throw dds::PeerLost("no " + who + " joined within " +
                          std::to_string(static_cast<int>(timeout_s)) + " s");
  }
}

void announce_ready(ReadyWriter& ready, const std::string& who,
                    const std::vector<std::string>& awaits,
                    const std::vector<std::string>& writes) {
  msg::EpisodeStatus r;
  r.source(who);
  r.awaits(awaits);
  r.writes(writes);
  ready.write(r);
}

std::map<std::string, std::vector<std::string>> await_ready(StatusReader& ready, double timeout_s) {
  std::map<std::string, std::vector<std::string>> seen;
  std::set<std::string> needed{"language", "mpc", "tracker"};
  auto missing = [&] {
    std::string m;
    for (const auto& n : needed)
      if (!seen.count(n)) m += (m.empty() ? "" : ", ") + n;
    return m;
  };
  try {
    wait_for_peers(
        [&] {
          while (auto r = ready.poll()) {
            seen[r->source()] = r->awaits();
            needed.insert(r->awaits().begin(), r->awaits().end());
          }
          return missing().empty();
        },
        timeout_s, "ready participants");
  } catch (const dds::PeerLost& e) {
    throw dds::PeerLost(std::string(e.what()) + " (not ready: " + missing() + ")");
  }
  return seen;
}

}  // namespace narrate::nodes
