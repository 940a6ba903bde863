// narrate viz: a live view of a run for Foxglove (or Lichtblick): "open connection" to
// ws://HOST:PORT.

#include <iostream>

#include "cli.hpp"
#include "narrate/introspect/introspect.hpp"

namespace narrate::cli {
namespace {

int viz(const std::vector<std::string>& args) {
  introspect::VizOptions o;
  std::string partition = env_string("NARRATE_PARTITION", "narrate");
  int domain = -1;
  int buffer_kb = static_cast<int>(o.client_buffer_bytes / 1024);
  ArgParser p("viz",
              "Serves the run's topics live to Foxglove or Lichtblick (Foxglove WebSocket,\n"
              "foxglove.websocket.v1): open a connection to ws://HOST:PORT. Every run topic is\n"
              "advertised with its ROS 2 schema; a client's samples go as CDR, and what a slow\n"
              "client cannot take is dropped, never slowing the run. Ctrl-C stops it.");
  p.option("--port", "N", "the port to listen on (default 8765; 0: any free one)", &o.port);
  p.option("--host", "ADDR", "the address to listen on (default 127.0.0.1; 0.0.0.0: every one)",
           &o.host);
  p.option("--domain", "N", "DDS domain id (default: NARRATE_DOMAIN or 0)", &domain);
  p.option("--partition", "NAME", "the run's partition (default: NARRATE_PARTITION or \"narrate\")",
           &partition);
  p.option("--client-buffer-kb", "KB",
           "unsent bytes a client may hold before its samples are dropped (default 4096)",
           &buffer_kb);
  if (!p.parse(args)) return kExitOk;
  if (o.port < 0 || o.port > 65535) throw UsageError{"--port must be 0 .. 65535"};
  if (buffer_kb < 64) throw UsageError{"--client-buffer-kb must be at least 64"};
  check_partition(partition);
  o.where = {dds_domain(domain), partition};
  o.client_buffer_bytes = static_cast<std::size_t>(buffer_kb) * 1024;
  stop_on_signals();
  const introspect::VizReport r = introspect::serve_viz(
      o,
      [&](int port) {
        std::cout << "viz: ws://" << o.host << ":" << port << " (domain " << o.where.domain
                  << ", partition " << o.where.partition << ")" << std::endl;
      },
      [] { return interrupted(); });
  std::cout << "viz: sent " << r.sent << " samples, dropped " << r.dropped << " for slow clients, "
            << r.protocol_errors << " bad client messages\n";
  return kExitOk;
}

}  // namespace

void register_viz_commands(Registry& registry) {
  registry.add({{"viz"}, "serve a run live to Foxglove / Lichtblick (WebSocket)", viz});
}

}  // namespace narrate::cli
