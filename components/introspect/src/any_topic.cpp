#include "any_topic.hpp"

#include <chrono>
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
  // The table's ROS 2 name is the one the generated type travels by (fastddsgen -typeros2).
  if (PubSub().getName() != dds::dds_type_name(type))
    throw std::logic_error(std::string("the type table names ") + PubSub().getName() + " " + type);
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
      ops<narrate_msgs::msg::CellDescription, narrate_msgs::msg::CellDescriptionPubSubType>(
          nodes::type::kCell),
      ops<narrate_msgs::msg::Clock, narrate_msgs::msg::ClockPubSubType>("narrate_msgs/msg/Clock"),
      ops<narrate_msgs::msg::RobotStates, narrate_msgs::msg::RobotStatesPubSubType>(
          "narrate_msgs/msg/RobotStates"),
      ops<narrate_msgs::msg::JointCommands, narrate_msgs::msg::JointCommandsPubSubType>(
          "narrate_msgs/msg/JointCommands"),
      ops<narrate_msgs::msg::SceneSample, narrate_msgs::msg::SceneSamplePubSubType>(
          "narrate_msgs/msg/SceneSample"),
      ops<narrate_msgs::msg::Decision, narrate_msgs::msg::DecisionPubSubType>(
          "narrate_msgs/msg/Decision"),
      ops<narrate_msgs::msg::Trajectory, narrate_msgs::msg::TrajectoryPubSubType>(
          "narrate_msgs/msg/Trajectory"),
      ops<narrate_msgs::msg::EpisodeStatus, narrate_msgs::msg::EpisodeStatusPubSubType>(
          "narrate_msgs/msg/EpisodeStatus"),
      ops<narrate_msgs::msg::UserMessage, narrate_msgs::msg::UserMessagePubSubType>(
          "narrate_msgs/msg/UserMessage"),
      ops<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType>("narrate_msgs/msg/Plan"),
      ops<narrate_msgs::msg::Formulation, narrate_msgs::msg::FormulationPubSubType>(
          "narrate_msgs/msg/Formulation"),
      ops<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>(nodes::type::kImage),
      ops<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>(
          nodes::type::kCameraInfo),
      ops<sensor_msgs::msg::PointCloud2, sensor_msgs::msg::PointCloud2PubSubType>(
          nodes::type::kPointCloud2),
      ops<narrate_msgs::msg::MarkerDetections, narrate_msgs::msg::MarkerDetectionsPubSubType>(
          nodes::type::kMarkers),
      ops<sensor_msgs::msg::JointState, sensor_msgs::msg::JointStatePubSubType>(
          nodes::type::kJointState),
      ops<tf2_msgs::msg::TFMessage, tf2_msgs::msg::TFMessagePubSubType>(nodes::type::kTf),
      ops<visualization_msgs::msg::MarkerArray, visualization_msgs::msg::MarkerArrayPubSubType>(
          nodes::type::kMarkerArray),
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

std::int64_t epoch_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

dds::TopicKind observer_kind(dds::TopicKind kind) {
  return kind == dds::TopicKind::Lockstep ? dds::TopicKind::Stream : kind;
}

std::unique_ptr<AnyWriter> make_writer(dds::Bus& bus, const nodes::TopicSpec& topic) {
  return ops_of(topic.type).writer(bus, topic);
}

}  // namespace narrate::introspect
