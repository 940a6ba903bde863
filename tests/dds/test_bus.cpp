// The DDS layer of the participants: a best-effort lockstep hop whose sample is lost is asked
// for again; a Subscription hands samples over as they arrive and notices its writers leaving.
// Readiness is the handshake of both sides' matches (the Bus's waits), never a sleep.

#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <narrate_msgs/EpisodePubSubTypes.h>
#include <unistd.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <vector>

#include "narrate/dds/bus.hpp"

namespace narrate::dds {
namespace {

using States = narrate_msgs::msg::RobotStates;
using Commands = narrate_msgs::msg::JointCommands;
using StatesPubSub = narrate_msgs::msg::RobotStatesPubSubType;
using CommandsPubSub = narrate_msgs::msg::JointCommandsPubSubType;

BusOptions options(const std::string& name, const std::string& test) {
  BusOptions o;
  o.domain = 77;
  o.partition = "test-bus-" + test + "-" + std::to_string(getpid());
  o.name = name;
  return o;
}

// How long a handshake may take before the test fails (a hang guard, not a timing).
constexpr double kMatchTimeout = 20.0;

// The two sides of one topic have seen each other: the writer its reader and the reader its
// writer (discovery is not symmetric; a sample sent before both hold may be lost).
template <class W, class R>
::testing::AssertionResult matched(const W& writer, const R& reader) {
  if (!writer.wait_matched(1, kMatchTimeout))
    return ::testing::AssertionFailure() << "the writer matched no reader";
  if (!reader.wait_writers(1, kMatchTimeout))
    return ::testing::AssertionFailure() << "the reader matched no writer";
  return ::testing::AssertionSuccess();
}

// The ticks a Subscription handed over, and a wait for them.
struct Ticks {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<unsigned long long> seen;

  void add(unsigned long long tick) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      seen.push_back(tick);
    }
    changed.notify_all();
  }
  // Every tick handed over once `count` have come; empty after the hang guard's time.
  std::vector<unsigned long long> wait_for(std::size_t count) {
    std::unique_lock<std::mutex> lock(mutex);
    if (!changed.wait_for(lock, std::chrono::duration<double>(kMatchTimeout),
                          [&] { return seen.size() >= count; }))
      return {};
    return seen;
  }
};

TEST(Bus, ParticipantsOfOneProcessLeaveTheirOwnTrafficToTheTransport) {
  // Fast DDS 2.9 deadlocks when two participants of one process hand each other their
  // liveliness announcements directly (eProsima/Fast-DDS#3115): only user data may go so, and
  // two participants of this process still talk.
  Bus a(options("narrate_test_a", "intraprocess")), b(options("narrate_test_b", "intraprocess"));
  EXPECT_EQ(
      eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings().intraprocess_delivery,
      eprosima::fastrtps::INTRAPROCESS_USER_DATA_ONLY);
  Writer<States, StatesPubSub> writer(a, "/robot/state", TopicKind::Lockstep);
  Reader<States, StatesPubSub> reader(b, "/robot/state", TopicKind::Lockstep);
  ASSERT_TRUE(matched(writer, reader));
  States s;
  s.tick(7);
  writer.write(s);
  const auto got =
      reader.wait_for([](const States& m) { return m.tick() == 7; }, {}, "a", kMatchTimeout);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->tick(), 7u);
}

TEST(Bus, AStreamSampleThatIsLostIsAskedForAgain) {
  // The tracker's side drops its first answer (as a lost sample would be): the simulator's
  // side asks again and gets the answer; nothing hangs.
  Bus tracker_bus(options("tracker", "ask"));
  Bus sim_bus(options("sim", "ask"));
  Writer<Commands, CommandsPubSub> commands(tracker_bus, "/tracker/command", TopicKind::Stream);
  std::atomic<int> requests{0};
  Subscription<States, StatesPubSub> states(tracker_bus, "/robot/state", TopicKind::Stream,
                                            [&](const States& s) {
                                              if (requests++ == 0) return;  // "lost"
                                              Commands c;
                                              c.tick(s.tick());
                                              commands.write(c);
                                            });
  Writer<States, StatesPubSub> out(sim_bus, "/robot/state", TopicKind::Stream);
  Reader<Commands, CommandsPubSub> in(sim_bus, "/tracker/command", TopicKind::Stream);
  ASSERT_TRUE(matched(out, states));
  ASSERT_TRUE(matched(commands, in));
  States s;
  s.tick(5);
  out.write(s);
  int asked = 0;
  std::optional<Commands> got;
  while (!got && asked < 200) {  // what the simulator does: ask again when the answer is late
    try {
      got = in.wait_for([](const Commands& c) { return c.tick() == 5; },
                        [](const Commands& c) { return c.tick() < 5; }, "the tracker", 0.05);
    } catch (const PeerLost&) {
      ++asked;
      out.write(s);
    }
  }
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->tick(), 5u);
  EXPECT_GE(asked, 1);
  EXPECT_GE(requests.load(), 2);
}

TEST(Bus, AWaitWithoutAskingAgainTimesOutNamingThePeerAndTopic) {
  Bus a(options("a", "timeout"));
  Reader<Commands, CommandsPubSub> in(a, "/tracker/command", TopicKind::Stream);
  try {
    in.wait_for([](const Commands&) { return true; }, {}, "the tracker participant", 0.1);
    FAIL() << "expected PeerLost";
  } catch (const PeerLost& e) {
    EXPECT_NE(std::string(e.what()).find("the tracker participant"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("/tracker/command"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("for 0.1 s"), std::string::npos) << e.what();
  }
}

TEST(Bus, AWaitForATickALaterOneOvertookIsGivenUpAndTheLaterOneStaysQueued) {
  // A participant behind a robot on its own clock: the sample it waits for was overwritten in
  // the history, a later one is there; the wait must end, and the later one be kept.
  Bus a(options("a", "overtaken")), b(options("b", "overtaken"));
  Writer<States, StatesPubSub> out(a, "/robot/state/mpc_tick", TopicKind::Lockstep);
  Reader<States, StatesPubSub> in(b, "/robot/state/mpc_tick", TopicKind::Lockstep);
  ASSERT_TRUE(matched(out, in));
  States st;
  for (unsigned long long k : {3ull, 5ull}) {
    st.tick(k);
    out.write(st);
  }
  const auto tick_is = [](unsigned long long k) {
    return [k](const States& m) { return m.tick() == k; };
  };
  bool overtaken = false;
  const auto four = in.wait_for(
      tick_is(4), [](const States& m) { return m.tick() < 4; }, "the simulator", kMatchTimeout,
      [&] { return !(overtaken = in.has([](const States& m) { return m.tick() > 4; })); });
  EXPECT_FALSE(four.has_value());
  EXPECT_TRUE(overtaken);
  EXPECT_FALSE(in.has(tick_is(3))) << "the older one was dropped on the way";
  const auto five = in.wait_for(tick_is(5), {}, "the simulator", kMatchTimeout);
  ASSERT_TRUE(five.has_value());
  EXPECT_EQ(five->tick(), 5u);
}

TEST(Bus, ASubscriptionHandsEverySampleOverInOrderAsItArrives) {
  // (Between two processes the handler runs in the middleware's thread; within one, Fast DDS
  // calls it from the writer's.)
  Bus reader_bus(options("reader", "thread"));
  Bus writer_bus(options("writer", "thread"));
  Ticks ticks;
  Subscription<States, StatesPubSub> sub(reader_bus, "/robot/state/mpc_tick", TopicKind::Lockstep,
                                         [&](const States& s) { ticks.add(s.tick()); });
  Writer<States, StatesPubSub> out(writer_bus, "/robot/state/mpc_tick", TopicKind::Lockstep);
  ASSERT_TRUE(matched(out, sub));
  for (unsigned long long k = 0; k < 20; ++k) {
    States s;
    s.tick(k);
    out.write(s);
  }
  out.flush(5.0);
  const std::vector<unsigned long long> got = ticks.wait_for(20);
  ASSERT_EQ(got.size(), 20u) << "the samples did not all arrive";
  for (unsigned long long k = 0; k < 20; ++k) EXPECT_EQ(got[k], k);
  EXPECT_TRUE(sub.lost().empty());
}

TEST(Bus, ASubscriptionNoticesItsWriterLeaving) {
  Bus reader_bus(options("reader", "leave"));
  Subscription<States, StatesPubSub> sub(reader_bus, "/robot/state", TopicKind::Stream,
                                         [](const States&) {});
  {
    Bus writer_bus(options("writer", "leave"));
    Writer<States, StatesPubSub> out(writer_bus, "/robot/state", TopicKind::Stream);
    ASSERT_TRUE(matched(out, sub));
    EXPECT_TRUE(sub.lost().empty());
  }
  ASSERT_TRUE(sub.wait_lost(kMatchTimeout)) << "the writer's leaving went unnoticed";
  EXPECT_THAT(sub.lost(), ::testing::HasSubstr("left the domain"));
  EXPECT_TRUE(sub.left());
  EXPECT_EQ(sub.writers(), 0);
}

}  // namespace
}  // namespace narrate::dds

namespace ros_names {

// ROS 2's names on the wire, as rmw_fastrtps gives them (so ros2 topic list/echo sees a run).
TEST(RosNames, TopicsTravelUnderRtAndComeBack) {
  EXPECT_EQ(narrate::dds::dds_topic_name("/robot/state"), "rt/robot/state");
  EXPECT_EQ(narrate::dds::ros_topic_name("rt/robot/state"), "/robot/state");
  EXPECT_EQ(narrate::dds::ros_topic_name("robot/state"), "");  // another DDS application's
  EXPECT_EQ(narrate::dds::ros_topic_name("rq/x/get_parametersRequest"), "");  // a service
  EXPECT_THROW(narrate::dds::dds_topic_name("robot/state"), std::invalid_argument);
}

TEST(RosNames, TypesTravelUnderTheirDdsNamesAndComeBack) {
  EXPECT_EQ(narrate::dds::dds_type_name("sensor_msgs/msg/Image"), "sensor_msgs::msg::dds_::Image_");
  EXPECT_EQ(narrate::dds::ros_type_name("sensor_msgs::msg::dds_::Image_"), "sensor_msgs/msg/Image");
  EXPECT_EQ(narrate::dds::ros_type_name("narrate::msg::Plan"), "");  // not a ROS 2 wire name
  EXPECT_THROW(narrate::dds::dds_type_name("Image"), std::invalid_argument);
}

// A writer in the run's partition names its topic by its ROS 2 name; on the wire it is rt/.
TEST(RosNames, AWriterSaysItsTopicByItsRos2Name) {
  narrate::dds::BusOptions o;
  o.partition = "ros-names-" + std::to_string(::getpid());
  narrate::dds::Bus bus(o);
  narrate::dds::Writer<narrate_msgs::msg::Clock, narrate_msgs::msg::ClockPubSubType> w(
      bus, "/clock", narrate::dds::TopicKind::Sampled);
  EXPECT_EQ(w.topic(), "/clock");
  EXPECT_NE(bus.participant().find_topic("rt/clock", eprosima::fastrtps::Duration_t(0)), nullptr);
}

}  // namespace ros_names

// docker/fastdds_udp.xml, the profile for containers without a common /dev/shm: once loaded,
// our participants write and read without data sharing, and still talk.
TEST(BusProfile, TheUdpOnlyProfileTurnsDataSharingOffAndSamplesStillArrive) {
  using eprosima::fastdds::dds::DomainParticipantFactory;
  ASSERT_EQ(DomainParticipantFactory::get_instance()->load_XML_profiles_file(
                std::string(NARRATE_SOURCE_DIR) + "/docker/fastdds_udp.xml"),
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  narrate::dds::BusOptions o;
  o.partition = "udp-profile-" + std::to_string(::getpid());
  narrate::dds::Bus a(o), b(o);
  for (auto kind : {narrate::dds::TopicKind::Stream, narrate::dds::TopicKind::Lockstep}) {
    EXPECT_EQ(a.writer_qos(kind).data_sharing().kind(), eprosima::fastdds::dds::OFF);
    EXPECT_EQ(a.reader_qos(kind).data_sharing().kind(), eprosima::fastdds::dds::OFF);
  }
  narrate::dds::Writer<narrate_msgs::msg::Clock, narrate_msgs::msg::ClockPubSubType> w(
      a, "/clock", narrate::dds::TopicKind::Lockstep);
  narrate::dds::Reader<narrate_msgs::msg::Clock, narrate_msgs::msg::ClockPubSubType> r(
      b, "/clock", narrate::dds::TopicKind::Lockstep);
  ASSERT_TRUE(w.wait_matched(1, 10.0));
  narrate_msgs::msg::Clock c;
  c.tick(42);
  w.write(c);
  const auto got = r.wait_for([](const narrate_msgs::msg::Clock& m) { return m.tick() == 42; }, {},
                              "the writer", 5.0);
  ASSERT_TRUE(got);
}
