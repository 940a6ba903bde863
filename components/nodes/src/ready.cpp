#include "ready.hpp"

#include <chrono>
#include <set>

#include "narrate/stop_signal/stop_signal.hpp"

namespace narrate::nodes {

Lacking& Lacking::need(const std::string& what, bool there) {
  if (!there) text_ += (text_.empty() ? "" : "; ") + what;
  return *this;
}

Lacking& Lacking::need(const std::string& topic, int have, int want, const char* what) {
  if (have >= want) return *this;  // checked every 5 ms: no text for what is there
  return need(topic + ": " + std::to_string(have) + " of " + std::to_string(want) + " " + what,
              have >= want);
}

void wait_for_peers(const std::function<Lacking()>& lacking, double timeout_s,
                    const std::string& who) {
  const StopSignal& stop = StopSignal::install();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (Lacking l = lacking(); !l.none(); l = lacking()) {
    // Matching is told by the middleware's listeners, which cannot wake us: look every 5 ms
    // (or at once on a stop request).
    if (stop.wait_for(0.005)) throw dds::PeerLost("stopped while waiting for " + who);
    if (std::chrono::steady_clock::now() >= deadline)
      throw dds::PeerLost("no " + who + " joined within " +
                          std::to_string(static_cast<int>(timeout_s)) + " s (lacking " + l.str() +
                          ")");
  }
}

void announce_ready(ReadyWriter& ready, const std::string& who,
                    const std::vector<std::string>& awaits,
                    const std::vector<std::string>& writes) {
  narrate_msgs::msg::EpisodeStatus r;
  r.source(who);
  r.awaits(awaits);
  r.writes(writes);
  ready.write(r);
}

std::map<std::string, std::vector<std::string>> await_ready(StatusReader& ready, double timeout_s) {
  std::map<std::string, std::vector<std::string>> seen;
  std::set<std::string> needed{"language", "mpc", "tracker"};
  wait_for_peers(
      [&] {
        while (auto r = ready.poll()) {
          seen[r->source()] = r->awaits();
          needed.insert(r->awaits().begin(), r->awaits().end());
        }
        Lacking l;
        for (const auto& n : needed) l.need(n + " ready", seen.count(n) > 0);
        return l;
      },
      timeout_s, "ready participants");
  return seen;
}

}  // namespace narrate::nodes
