#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>

#include <chrono>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "narrate/dds/bus.hpp"
#include "narrate/introspect/introspect.hpp"

namespace narrate::introspect {
namespace {

using namespace eprosima::fastrtps::rtps;

std::string key_of(const GuidPrefix_t& p) {
  std::ostringstream s;
  s << p;
  return s.str();
}

// Collects what discovery reports, in the middleware's thread.
class Collector : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  explicit Collector(std::string partition) : partition_(std::move(partition)) {}

  std::vector<SeenTopic> topics() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::map<std::string, SeenTopic> by_name;
    for (const auto& [guid, e] : endpoints_) {
      if (!partition_.empty() && !e.partitions.count(partition_)) continue;
      SeenTopic& t = by_name[e.topic];
      const std::string ros_name = dds::ros_topic_name(e.topic);
      const std::string ros_type = dds::ros_type_name(e.type);
      t.name = ros_name.empty() ? e.topic : ros_name;
      t.type = ros_type.empty() ? e.type : ros_type;
      t.wire_name = e.topic;
      t.wire_type = e.type;
      t.partitions.insert(e.partitions.begin(), e.partitions.end());
      const auto p = names_.find(e.participant);
      const std::string who = p != names_.end() && !p->second.empty() ? p->second : e.participant;
      (e.writer ? t.writers : t.readers).insert(who);
    }
    std::vector<SeenTopic> out;
    for (auto& [name, t] : by_name) out.push_back(std::move(t));
    return out;
  }

 private:
  struct Endpoint {
    std::string topic, type, participant;
    std::set<std::string> partitions;
    bool writer = false;
  };

  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    names_[key_of(info.info.m_guid.guidPrefix)] = info.info.m_participantName.to_string();
  }
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              WriterDiscoveryInfo&& info) override {
    const bool gone = info.status == WriterDiscoveryInfo::REMOVED_WRITER;
    note(info.info.guid(), gone, true, info.info.topicName().to_string(),
         info.info.typeName().to_string(), info.info.m_qos.m_partition.names());
  }
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                               ReaderDiscoveryInfo&& info) override {
    const bool gone = info.status == ReaderDiscoveryInfo::REMOVED_READER;
    note(info.info.guid(), gone, false, info.info.topicName().to_string(),
         info.info.typeName().to_string(), info.info.m_qos.m_partition.names());
  }
  void note(const GUID_t& guid, bool gone, bool writer, std::string topic, std::string type,
            const std::vector<std::string>& partitions) {
    std::ostringstream key;
    key << guid;
    std::lock_guard<std::mutex> lock(mutex_);
    if (gone) {
      endpoints_.erase(key.str());
      return;
    }
    Endpoint& e = endpoints_[key.str()];
    e.topic = std::move(topic);
    e.type = std::move(type);
    e.participant = key_of(guid.guidPrefix);
    e.writer = writer;
    e.partitions = partitions.empty() ? std::set<std::string>{""}
                                      : std::set<std::string>(partitions.begin(), partitions.end());
  }

  std::string partition_;
  mutable std::mutex mutex_;
  std::map<std::string, std::string> names_;   // participant GUID prefix -> name
  std::map<std::string, Endpoint> endpoints_;  // endpoint GUID -> what it is
};

}  // namespace

std::vector<SeenTopic> discover_topics(const Where& where, double wait_s) {
  Collector collector(where.partition);
  dds::BusOptions b;
  b.domain = where.domain;
  b.partition = "narrate_topic_list";  // its own: it has no endpoints anyway
  b.name = "narrate_topic_list";
  b.discovery = &collector;
  {
    dds::Bus bus(b);
    std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
  }  // the participant is gone before the collector
  return collector.topics();
}

}  // namespace narrate::introspect
