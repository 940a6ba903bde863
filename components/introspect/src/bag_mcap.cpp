// MCAP bags (storage::mcap_sink, read_mcap): profile ros2, one ros2msg schema per type with its
// dependencies, channels with rosbag2's offered_qos_profiles, our recording's facts as a
// "narrate" metadata record.

#include <cstdlib>
#include <map>

#include "bag_formats.hpp"
#include "narrate/mcap/mcap.hpp"
#include "narrate/msgs/definitions.hpp"

namespace narrate::introspect::storage {
namespace {

constexpr const char* kMetadata = "narrate";

class McapSink final : public Sink {
 public:
  McapSink(const std::string& path, const std::vector<Topic>& topics, const Meta& meta)
      : writer_(path) {
    writer_.add_metadata(kMetadata, {{"started", meta.started},
                                     {"domain", meta.domain},
                                     {"partition", meta.partition},
                                     {"version", meta.version},
                                     {"start_ns", std::to_string(meta.start_ns)}});
    std::map<std::string, std::uint16_t> schemas;  // by type: one schema each
    for (const Topic& t : topics) {
      auto s = schemas.find(t.type);
      if (s == schemas.end())
        s = schemas.emplace(t.type, writer_.add_schema(t.type, "ros2msg", schema_of(t))).first;
      channels_.push_back(
          writer_.add_channel(s->second, t.name, "cdr", {{"offered_qos_profiles", t.qos}}));
    }
    sequences_.assign(topics.size(), 0);
  }
  ~McapSink() override = default;

  void write(std::vector<Sample> samples) override {
    mcap::Message m;
    for (Sample& s : samples) {
      m.channel_id = channels_.at(s.topic);
      m.sequence = ++sequences_[s.topic];
      m.log_time = m.publish_time = static_cast<std::uint64_t>(s.time_ns);
      m.data = std::move(s.data);
      writer_.write(m);
    }
  }
  void flush() override { writer_.flush(); }
  void close() override { writer_.close(); }

 private:
  static std::string schema_of(const Topic& t) {
    try {
      return msgs::ros2msg_schema(t.type);
    } catch (const std::invalid_argument& e) {  // a type without its .msg file in idl/
      throw std::logic_error(t.name + ": " + e.what());
    }
  }

  mcap::Writer writer_;
  std::vector<std::uint16_t> channels_;  // by topic index
  std::vector<std::uint32_t> sequences_;
};

}  // namespace

std::unique_ptr<Sink> mcap_sink(const std::string& path, const std::vector<Topic>& topics,
                                const Meta& meta) {
  return std::make_unique<McapSink>(path, topics, meta);
}

Contents read_mcap(const std::string& path) {
  mcap::Contents c = mcap::read(path);
  Contents out;
  out.format = "mcap";
  out.compression = c.compression;
  out.chunks = static_cast<long>(c.chunks);
  std::map<std::uint16_t, std::string> schema_names;
  for (const mcap::Schema& s : c.schemas) schema_names[s.id] = s.name;
  std::map<std::uint16_t, std::size_t> topic_of;  // channel id -> topic index
  for (const mcap::Channel& ch : c.channels) {
    topic_of[ch.id] = out.topics.size();
    const auto qos = ch.metadata.find("offered_qos_profiles");
    out.topics.push_back(
        {ch.topic, schema_names[ch.schema_id], qos == ch.metadata.end() ? "" : qos->second});
  }
  for (mcap::Message& m : c.messages)
    out.samples.push_back(
        {topic_of.at(m.channel_id), static_cast<std::int64_t>(m.log_time), std::move(m.data)});
  if (const auto meta = c.metadata.find(kMetadata); meta != c.metadata.end()) {
    auto& v = meta->second;
    out.meta = {v["started"], v["domain"], v["partition"], v["version"],
                std::strtoll(v["start_ns"].c_str(), nullptr, 10)};
  }
  if (!out.meta.start_ns && !out.samples.empty()) out.meta.start_ns = out.samples.front().time_ns;
  for (const mcap::Problem& p : c.problems)
    out.problems.push_back(mcap::to_string(p) + "; " + std::to_string(out.samples.size()) +
                           " samples before it are intact");
  return out;
}

}  // namespace narrate::introspect::storage
