#include "any_topic.hpp"

#include <cstring>

#include "narrate/core/error.hpp"
#include "to_json.hpp"

namespace narrate::introspect {
namespace {

template <class T, class PubSub>
class Sample final : public AnySample {
 public:
  explicit Sample(const T& m) : m_(m) {}
  nlohmann::json json() const override { return to_json(m_); }
  std::vector<std::uint8_t> cdr() const override {
    PubSub ps;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(
        ps.getSerializedSizeProvider(const_cast<T*>(&m_))());
    if (!ps.serialize(const_cast<T*>(&m_), &payload))
      throw std::runtime_error("cannot serialize a " + std::string(ps.getName()));
    return {payload.data, payload.data + payload.length};
  }

 private:
  const T& m_;
};

template <class T, class PubSub>
class Writer final : public AnyWriter {
 public:
  Writer(dds::Bus& bus, const nodes::TopicSpec& t) : topic_(t.name), writer_(bus, t.name, t.kind) {}
  void write_cdr(const std::vector<std::uint8_t>& bytes) override {
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(bytes.size()));
    if (!bytes.empty()) std::memcpy(payload.data, bytes.data(), bytes.size());
    payload.length = static_cast<uint32_t>(bytes.size());
    T m;
    bool ok = false;
    try {
      ok = PubSub().deserialize(&payload, &m);
    } catch (const std::exception&) {  // fastcdr throws on a short buffer
    }
    if (!ok)
      throw InputError(topic_ + ": " + std::to_string(bytes.size()) + " bytes that are not a " +
                       PubSub().getName());
    writer_.write(m);
  }
  int matched() const override { return writer_.matched(); }

 private:
  std::string topic_;
  dds::Writer<T, PubSub> writer_;
};

struct TypeOps {
  const char* type;
  std::shared_ptr<void> (*subscribe)(dds::Bus&, const nodes::TopicSpec&, dds::TopicKind,
                                     std::function<void(const AnySample&)>);
  std::unique_ptr<AnyWriter> (*writer)(dds::Bus&, const nodes::TopicSpec&);
};

template <class T, class PubSub>
TypeOps ops(const char* type) {
  return {type,
          [](dds::Bus& bus, const nodes::TopicSpec& t, dds::TopicKind kind,
             std::function<void(const AnySample&)> on_sample) -> std::shared_ptr<void> {
            return std::make_shared<dds::Subscription<T, PubSub>>(
                bus, t.name, kind,
                [f = std::move(on_sample)](const T& m) { f(Sample<T, PubSub>(m)); });
          },
          [](dds::Bus& bus, const nodes::TopicSpec& t) -> std::unique_ptr<AnyWriter> {
            return std::make_unique<Writer<T, PubSub>>(bus, t);
          }};
}

const TypeOps& ops_of(const std::string& type) {
  static const std::vector<TypeOps> all = {
      ops<std_msgs::msg::String, std_msgs::msg::StringPubSubType>(nodes::type::kString),
      ops<msg::CellDescription, msg::CellDescriptionPubSubType>(nodes::type::kCell),
      ops<msg::Clock, msg::ClockPubSubType>("narrate::msg::Clock"),
      ops<msg::RobotStates, msg::RobotStatesPubSubType>("narrate::msg::RobotStates"),
      ops<msg::JointCommands, msg::JointCommandsPubSubType>("narrate::msg::JointCommands"),
      ops<msg::SceneSample, msg::SceneSamplePubSubType>("narrate::msg::SceneSample"),
      ops<msg::Decision, msg::DecisionPubSubType>("narrate::msg::Decision"),
      ops<msg::Trajectory, msg::TrajectoryPubSubType>("narrate::msg::Trajectory"),
      ops<msg::EpisodeStatus, msg::EpisodeStatusPubSubType>("narrate::msg::EpisodeStatus"),
      ops<msg::UserMessage, msg::UserMessagePubSubType>("narrate::msg::UserMessage"),
      ops<msg::Plan, msg::PlanPubSubType>("narrate::msg::Plan"),
      ops<msg::Formulation, msg::FormulationPubSubType>("narrate::msg::Formulation"),
      ops<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>(nodes::type::kImage),
      ops<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>(
          nodes::type::kCameraInfo),
      ops<sensor_msgs::msg::PointCloud2, sensor_msgs::msg::PointCloud2PubSubType>(
          nodes::type::kPointCloud2),
      ops<msg::MarkerDetections, msg::MarkerDetectionsPubSubType>(nodes::type::kMarkers),
  };
  for (const TypeOps& o : all)
    if (type == o.type) return o;
  throw std::logic_error("no reader or writer for type " + type);  // a new type in the table
}

}  // namespace

std::shared_ptr<void> subscribe_any(dds::Bus& bus, const nodes::TopicSpec& topic,
                                    dds::TopicKind kind,
                                    std::function<void(const AnySample&)> on_sample) {
  return ops_of(topic.type).subscribe(bus, topic, kind, std::move(on_sample));
}

std::unique_ptr<AnyWriter> make_writer(dds::Bus& bus, const nodes::TopicSpec& topic) {
  return ops_of(topic.type).writer(bus, topic);
}

}  // namespace narrate::introspect
