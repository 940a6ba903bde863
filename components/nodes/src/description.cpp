#include "description.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "cell_convert.hpp"
#include "narrate/core/error.hpp"
#include "narrate/nodes/topics.hpp"
#include "narrate/stop_signal/stop_signal.hpp"
#include "narrate/urdf/compose.hpp"

namespace narrate::nodes {

std::string cell_urdf(const episode::CellDescription& cell) {
  std::vector<PlacedUrdf> robots;
  for (const auto& a : cell.arms) {
    PlacedUrdf r;
    r.xml = a.urdf;
    r.origin.source = a.urdf_source();
    r.prefix = a.name.empty() ? "" : a.name + "_";
    r.position = {a.base_position.x(), a.base_position.y(), a.base_position.z()};
    r.orientation = {a.base_orientation.x(), a.base_orientation.y(), a.base_orientation.z(),
                     a.base_orientation.w()};
    robots.push_back(std::move(r));
  }
  return compose_cell_urdf("narrate_cell", robots);
}

CellPublisher::CellPublisher(dds::Bus& bus, const episode::CellDescription& cell)
    : cell_(bus, topic::kCell, dds::TopicKind::Latched),
      urdf_(bus, topic::kRobotDescription, dds::TopicKind::Latched) {
  std_msgs::msg::String urdf;
  urdf.data(cell_urdf(cell));
  narrate_msgs::msg::CellDescription m = to_msg(cell);
  cell_.write(m);
  urdf_.write(urdf);
}

LatchedText::LatchedText(dds::Bus& bus, const std::string& topic, const std::string& text)
    : writer_(bus, topic, dds::TopicKind::Latched) {
  std_msgs::msg::String m;
  m.data(text);
  writer_.write(m);
}

namespace {

// Waits for usable samples of a latched topic: `take` returns normally for a usable one and
// throws InputError (logged, the next awaited) for one it refuses.
template <class Msg, class PubSub>
void await_latched(dds::Bus& bus, const std::string& topic, const std::string& what,
                   const std::string& writer, double timeout_s, const std::string& who,
                   const std::function<void(const Msg&)>& take) {
  dds::Reader<Msg, PubSub> reader(bus, topic, dds::TopicKind::Latched);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  const StopSignal& stop = StopSignal::install();
  std::string fault;
  for (;;) {
    const double left =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    std::optional<Msg> m;
    try {
      m = reader.wait_for([](const Msg&) { return true; }, {}, writer + " (its " + what + ")",
                          std::max(left, 0.0), [&] { return !stop.requested(); });
    } catch (const dds::PeerLost&) {
      if (!fault.empty())
        throw InputError(fmt::format("{}: no usable {} within {} s; the last: {}", topic, what,
                                     timeout_s, fault));
      throw;
    }
    if (!m) throw dds::PeerLost(who + ": stopped while waiting for " + topic);
    try {
      take(*m);
      return;
    } catch (const InputError& e) {
      fault = e.what();
      spdlog::error("{}: {}: {}; waiting for a usable one, the arms hold", who, topic, fault);
    }
  }
}

}  // namespace

void await_text(dds::Bus& bus, const std::string& topic, const std::string& what,
                const std::string& writer, double timeout_s, const std::string& who,
                const std::function<void(const std::string&)>& take) {
  await_latched<std_msgs::msg::String, std_msgs::msg::StringPubSubType>(
      bus, topic, what, writer, timeout_s, who,
      [&](const std_msgs::msg::String& m) { take(m.data()); });
}

Setup await_setup(dds::Bus& bus, const runner::RunOptions& o, double timeout_s,
                  const std::string& who) {
  std::optional<Setup> setup;
  await_latched<narrate_msgs::msg::CellDescription, narrate_msgs::msg::CellDescriptionPubSubType>(
      bus, topic::kCell, "cell description", "the robot side", timeout_s, who,
      [&](const narrate_msgs::msg::CellDescription& m) { setup = setup_of(from_msg(m), o); });
  return std::move(*setup);
}

}  // namespace narrate::nodes
