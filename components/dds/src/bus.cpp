#include "narrate/dds/bus.hpp"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <cstdio>
#include <cstdlib>

#include "narrate/core/error.hpp"
#include "narrate/dds/ros_names.hpp"

namespace narrate::dds {

std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", s);
  return text;
}

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;

namespace {

// Participant ids on one host that discovery announces itself to by unicast: a whole perception
// run is 7 participants, observers and two runs side by side (tests) a few more.
constexpr uint32_t kLocalPeers = 64;

// UDP only, unless NARRATE_DDS_TRANSPORT=shm asks for Fast DDS's own choice (UDP and shared
// memory). Its shared-memory transport re-creates a port whose listeners do not answer a health
// check within 1 s, and a participant starved of CPU that long is then cut off from every one
// that joins after: on a loaded 2-core machine runs did not start, participants seeing none of
// their peers. Sockets belong to the kernel, which also cleans up after a killed process. The
// fixed-size types still go through shared memory by data sharing, which has no such check.
void configure_transport(DomainParticipantQos& pq, int domain) {
  const char* env = std::getenv("NARRATE_DDS_TRANSPORT");
  const std::string kind = env ? env : "udp";
  if (kind == "shm") return;
  if (kind != "udp")
    throw InputError("NARRATE_DDS_TRANSPORT: \"" + kind +
                     "\" is neither udp (the default) nor shm");
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->maxInitialPeersRange = kLocalPeers;
  pq.transport().use_builtin_transports = false;
  pq.transport().user_transports.push_back(udp);
  // Discovery announces to the domain's multicast group (other hosts) and, so that one host needs
  // no multicast (a container's loopback has none), to the first kLocalPeers participant ports
  // of 127.0.0.1.
  auto& peers = pq.wire_protocol().builtin.initialPeersList;
  eprosima::fastrtps::rtps::Locator_t group, local;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(group, 239, 255, 0, 1);
  group.port = pq.wire_protocol().port.getMulticastPort(static_cast<uint32_t>(domain));
  eprosima::fastrtps::rtps::IPLocator::setIPv4(local, 127, 0, 0, 1);
  local.port = 0;  // every participant id below kLocalPeers
  peers.push_back(group);
  peers.push_back(local);
}

// Participants of one process (tests; a recorder beside a player) hand each other their samples
// directly. Fast DDS 2.9 does so for its own liveliness announcements too, and two participants
// announcing to each other at once take their discovery locks in opposite orders: both hang
// (eProsima/Fast-DDS#3115; seen once in Bag.RecordsInfoAndPlaysBackTheSamplesAsTheyCame). Its
// own traffic goes by the transport, user data still directly. Before the first participant.
void configure_library() {
  static const bool configured = [] {
    eprosima::fastrtps::LibrarySettingsAttributes s;
    s.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_USER_DATA_ONLY;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(s);
    return true;
  }();
  (void)configured;
}

}  // namespace

Bus::Bus(BusOptions options) : options_(std::move(options)) {
  if (options_.domain < 0 || options_.domain > 232)
    throw std::invalid_argument("DDS: domain id " + std::to_string(options_.domain) +
                                " is outside 0..232");
  configure_library();
  DomainParticipantQos pq = PARTICIPANT_QOS_DEFAULT;
  pq.name(options_.name);
  // A participant that dies without saying goodbye is dropped after this lease (the topic
  // liveliness below notices much sooner).
  pq.wire_protocol().builtin.discovery_config.leaseDuration = Duration_t(3.0);
  pq.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod = Duration_t(1.0);
  configure_transport(pq, options_.domain);
  participant_ = DomainParticipantFactory::get_instance()->create_participant(
      options_.domain, pq, options_.discovery, StatusMask::none());
  if (!participant_)
    throw std::runtime_error("DDS: cannot create a participant in domain " +
                             std::to_string(options_.domain));
  // "" is DDS's default partition, the one ROS 2 nodes are in.
  PublisherQos pub = PUBLISHER_QOS_DEFAULT;
  if (!options_.partition.empty()) pub.partition().push_back(options_.partition.c_str());
  publisher_ = participant_->create_publisher(pub);
  SubscriberQos sub = SUBSCRIBER_QOS_DEFAULT;
  if (!options_.partition.empty()) sub.partition().push_back(options_.partition.c_str());
  subscriber_ = participant_->create_subscriber(sub);
  if (!publisher_ || !subscriber_)
    throw std::runtime_error("DDS: cannot create a publisher/subscriber");
}

Bus::~Bus() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

Topic& Bus::topic(const std::string& name, TypeSupport type) {
  const std::string wire = dds_topic_name(name);  // as ROS 2 names it, so its tools see it
  for (Topic* t : topics_)
    if (t->get_name() == wire) return *t;
  if (!participant_->find_type(type.get_type_name())) type.register_type(participant_);
  Topic* t = participant_->create_topic(wire, type.get_type_name(), TOPIC_QOS_DEFAULT);
  if (!t) throw std::runtime_error("DDS: cannot create topic " + name);
  topics_.push_back(t);
  return *t;
}

namespace {

template <class Qos>
void watch_liveliness(Qos& q, double lease) {
  q.liveliness().kind = AUTOMATIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = Duration_t(lease);
  q.liveliness().announcement_period = Duration_t(lease / 4.0);  // a few misses before "lost"
}

template <class Qos>
void configure(Qos& q, TopicKind kind, double lease) {
  const KindQos p = qos_of(kind, lease);
  q.reliability().kind = p.reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind =
      p.transient_local ? TRANSIENT_LOCAL_DURABILITY_QOS : VOLATILE_DURABILITY_QOS;
  q.history().kind = KEEP_LAST_HISTORY_QOS;
  q.history().depth = p.depth;
  if (p.liveliness_lease_s > 0) watch_liveliness(q, p.liveliness_lease_s);
}

}  // namespace

// How each kind of topic travels (topic_kind.hpp): every kind keeps the last `depth` samples.
KindQos qos_of(TopicKind kind, double lease) {
  switch (kind) {
    case TopicKind::Stream:
      return {false, false, 64, lease};
    case TopicKind::Lockstep:  // transient local: a reader its writer matched late still gets
                               // the tick's sample (an observer can make a count of matched
                               // readers look complete before every participant's is)
      return {true, true, 64, lease};
    case TopicKind::Latched:
      return {true, true, 1, 0.0};
    case TopicKind::Events:  // the simulator waits on the language participant's status
      return {true, true, 64, lease};
    case TopicKind::Frames:
      return {true, true, 2, lease};
    case TopicKind::Sampled:
      break;
  }
  return {false, false, 1, 0.0};
}

// Both start from the defaults a Fast DDS XML profile may set (FASTRTPS_DEFAULT_PROFILES_FILE:
// docker/fastdds_udp.xml turns data sharing off for containers without a common /dev/shm).
DataWriterQos Bus::writer_qos(TopicKind kind) const {
  DataWriterQos q = publisher_->get_default_datawriter_qos();
  configure(q, kind, options_.liveliness_lease_s);
  if (kind != TopicKind::Sampled && kind != TopicKind::Stream) {
    // Lockstep: a lost sample is repaired at once, not after the default 3 s heartbeat.
    q.reliable_writer_qos().times.heartbeatPeriod = Duration_t(0.02);
    q.reliable_writer_qos().times.nackResponseDelay = Duration_t(0.0);
  }
  // Large samples go out in fragments from the middleware's thread.
  q.publish_mode().kind =
      kind == TopicKind::Frames ? ASYNCHRONOUS_PUBLISH_MODE : SYNCHRONOUS_PUBLISH_MODE;
  return q;
}

DataReaderQos Bus::reader_qos(TopicKind kind) const {
  DataReaderQos q = subscriber_->get_default_datareader_qos();
  configure(q, kind, options_.liveliness_lease_s);
  q.reliable_reader_qos().times.heartbeatResponseDelay = Duration_t(0.0);
  return q;
}

}  // namespace narrate::dds
