#include "raw_topic.hpp"

#include <cstring>
#include <vector>

#include "any_topic.hpp"

namespace narrate::introspect {
namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

// A sample as its bytes.
struct RawSample {
  std::vector<std::uint8_t> bytes;
};

// Any run type by its wire name, its samples kept as they travel.
class RawType final : public eprosima::fastdds::dds::TopicDataType {
 public:
  RawType(const std::string& wire_name, std::uint32_t max_size) {
    setName(wire_name.c_str());
    m_typeSize = max_size;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const auto& b = static_cast<RawSample*>(data)->bytes;
    if (b.size() > payload->max_size) return false;
    std::memcpy(payload->data, b.data(), b.size());
    payload->length = static_cast<std::uint32_t>(b.size());
    return true;
  }
  bool deserialize(SerializedPayload_t* payload, void* data) override {
    auto& b = static_cast<RawSample*>(data)->bytes;
    b.assign(payload->data, payload->data + payload->length);  // capacity kept between samples
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return
        [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
  }
  // The middleware owns what it creates through these two.
  void* createData() override { return std::make_unique<RawSample>().release(); }
  void deleteData(void* data) override {
    std::unique_ptr<RawSample> owned(static_cast<RawSample*>(data));
  }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

class RawReader final : public eprosima::fastdds::dds::DataReaderListener {
 public:
  RawReader(dds::Bus& bus, const nodes::TopicSpec& t, dds::TopicKind kind,
            std::function<void(const std::uint8_t*, std::size_t)> on_sample)
      : bus_(bus), on_sample_(std::move(on_sample)) {
    auto& topic = bus.topic(t.name, eprosima::fastdds::dds::TypeSupport(
                                        std::make_unique<RawType>(dds::dds_type_name(t.type),
                                                                  max_serialized_size(t.type))
                                            .release()));
    reader_ = bus.subscriber().create_datareader(
        &topic, bus.reader_qos(kind), this, eprosima::fastdds::dds::StatusMask::data_available());
    if (!reader_) throw std::runtime_error("DDS: cannot create a reader for " + t.name);
  }
  ~RawReader() override {
    reader_->set_listener(nullptr);
    bus_.subscriber().delete_datareader(reader_);
  }
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;

 private:
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    eprosima::fastdds::dds::SampleInfo info;
    try {
      while (r->take_next_sample(&sample_, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        if (info.valid_data) on_sample_(sample_.bytes.data(), sample_.bytes.size());
    } catch (const std::exception&) {  // a writer died holding its shared memory: it is gone
    }
  }

  dds::Bus& bus_;
  std::function<void(const std::uint8_t*, std::size_t)> on_sample_;
  RawSample sample_;  // only the middleware's thread touches it
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace

std::shared_ptr<void> subscribe_raw(
    dds::Bus& bus, const nodes::TopicSpec& topic, dds::TopicKind kind,
    std::function<void(const std::uint8_t* data, std::size_t size)> on_sample) {
  return std::make_shared<RawReader>(bus, topic, kind, std::move(on_sample));
}

}  // namespace narrate::introspect
