#pragma once
// The readiness handshake before tick 0. Discovery is not symmetric: a writer may see a reader
// before that reader sees the writer, and a volatile sample sent in between is lost to it. So
// every participant waits until its readers see their writers and its writers their readers,
// then says so on /episode/ready; the simulator starts tick 0 only when all three have, and
// every participant one of them said it reads from (perception, the cameras).

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "setup.hpp"

namespace narrate::nodes {

using ReadyWriter = StatusWriter;

/// What a participant still lacks before it can say it is ready, peer by peer, so that one
/// that gives up names what never came ("/mpc/trajectory: 0 of 1 writers").
class Lacking {
 public:
  /// `reader` needs `want` writers.
  template <class Reader>
  Lacking& writers_of(const Reader& reader, int want) {
    return need(reader.topic(), reader.writers(), want, "writers");
  }
  /// `writer` needs `want` readers.
  template <class Writer>
  Lacking& readers_of(const Writer& writer, int want) {
    return need(writer.topic(), writer.matched(), want, "readers");
  }
  /// `what` is needed and `there` tells whether it came.
  Lacking& need(const std::string& what, bool there);
  bool none() const { return text_.empty(); }
  const std::string& str() const { return text_; }

 private:
  Lacking& need(const std::string& topic, int have, int want, const char* what);
  std::string text_;
};

/// Waits until nothing is `lacking` (this participant's peers discovered and matched). Throws
/// dds::PeerLost naming `who` and what is still lacking after `timeout_s`, or when a stop is
/// requested.
void wait_for_peers(const std::function<Lacking()>& lacking, double timeout_s,
                    const std::string& who);

/// Says on /episode/ready that participant `who` is matched; `awaits`: the participants it reads
/// from (the simulator waits for them too), `writes`: the topics it writes.
void announce_ready(ReadyWriter& ready, const std::string& who,
                    const std::vector<std::string>& awaits = {},
                    const std::vector<std::string>& writes = {});

/// The simulator's side: waits until the language, MPC and tracker participants, and every
/// participant an announcement awaits, have announced themselves on `ready`. Returns what each
/// awaits, by participant. Throws dds::PeerLost naming the missing ones after `timeout_s` or
/// when a stop is requested.
std::map<std::string, std::vector<std::string>> await_ready(StatusReader& ready, double timeout_s);

}  // namespace narrate::nodes
