// narrate topic list|echo: discovery of a domain's topics, and run topics printed as JSON, seen
// by a participant of their own as a user's terminal would.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <future>
#include <mutex>
#include <nlohmann/json.hpp>

#include <narrate_msgs/EpisodePubSubTypes.h>

#include "cli/run_cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/dds/bus.hpp"
#include "narrate/introspect/introspect.hpp"

namespace narrate {
namespace {

using nlohmann::json;
using ::testing::Contains;
using ::testing::HasSubstr;

std::string unique_partition(const std::string& what) {
  return "test-topic-" + what + "-" + std::to_string(getpid());
}

dds::BusOptions bus_in(const std::string& partition, const std::string& name) {
  dds::BusOptions b;
  b.partition = partition;
  b.name = name;
  return b;
}

TEST(TopicList, SeesTopicsWithTheirTypePartitionAndParticipants) {
  const std::string partition = unique_partition("list");
  dds::Bus bus(bus_in(partition, "test_planner"));
  dds::Writer<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType> plans(
      bus, "/language/plan", dds::TopicKind::Latched);
  dds::Reader<narrate_msgs::msg::Clock, narrate_msgs::msg::ClockPubSubType> clock(
      bus, "/clock", dds::TopicKind::Sampled);
  const auto seen = introspect::discover_topics({0, partition}, 1.5);
  const auto find = [&](const std::string& name) -> const introspect::SeenTopic* {
    for (const auto& t : seen)
      if (t.name == name) return &t;
    return nullptr;
  };
  const introspect::SeenTopic* plan = find("/language/plan");
  ASSERT_NE(plan, nullptr);
  // ROS 2's names, and on the wire rmw_fastrtps's, so that ROS 2 tools see the topic.
  EXPECT_EQ(plan->type, "narrate_msgs/msg/Plan");
  EXPECT_EQ(plan->wire_name, "rt/language/plan");
  EXPECT_EQ(plan->wire_type, "narrate_msgs::msg::dds_::Plan_");
  EXPECT_THAT(plan->partitions, Contains(partition));
  EXPECT_THAT(plan->writers, Contains("test_planner"));
  EXPECT_TRUE(plan->readers.empty());
  const introspect::SeenTopic* c = find("/clock");
  ASSERT_NE(c, nullptr);
  EXPECT_THAT(c->readers, Contains("test_planner"));
  // Another partition's view has none of them.
  for (const auto& t : introspect::discover_topics({0, partition + "-other"}, 1.0))
    EXPECT_THAT(t.partitions, ::testing::Not(Contains(partition))) << t.name;
}

TEST(TopicEcho, PrintsTheLatchedPlanAsJson) {
  const std::string partition = unique_partition("echo-plan");
  dds::Bus bus(bus_in(partition, "test_planner"));
  dds::Writer<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType> plans(
      bus, "/language/plan", dds::TopicKind::Latched);
  narrate_msgs::msg::Plan p;
  p.instruction("stack all cubes on top of the blue one");
  p.designer("offline");
  p.tasks({"open_gripper()", "move the gripper 10 cm above the red cube"});
  plans.write(p);  // before the echo joins: it gets the latched one
  std::vector<std::string> lines;
  const long n = introspect::echo_topic({0, partition}, "/language/plan", 1, 10.0,
                                        [&](const std::string& l) { lines.push_back(l); }, {});
  ASSERT_EQ(n, 1);
  const json j = json::parse(lines.at(0));
  EXPECT_EQ(j["instruction"], "stack all cubes on top of the blue one");
  EXPECT_EQ(j["tasks"].size(), 2u);
  EXPECT_EQ(j["tasks"][1], "move the gripper 10 cm above the red cube");
}

// The lines an echo printed, and a bounded wait for the next one.
struct Printed {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<json> lines;

  void add(const std::string& line) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      lines.push_back(json::parse(line));
    }
    changed.notify_all();
  }
  std::size_t count() {
    std::lock_guard<std::mutex> lock(mutex);
    return lines.size();
  }
  // True once more than `seen` lines are printed; false after `timeout`.
  bool wait_beyond(std::size_t seen, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex);
    return changed.wait_for(lock, timeout, [&] { return lines.size() > seen; });
  }
};

TEST(TopicEcho, PrintsAStreamSampleBySampleWithTheArmsItHas) {
  const std::string partition = unique_partition("echo-states");
  dds::Bus bus(bus_in(partition, "test_sim"));
  dds::Writer<narrate_msgs::msg::RobotStates, narrate_msgs::msg::RobotStatesPubSubType> states(
      bus, "/robot/state", dds::TopicKind::Stream);
  Printed printed;
  auto echoed = std::async(std::launch::async, [&] {
    return introspect::echo_topic({0, partition}, "/robot/state", 3, 20.0,
                                  [&](const std::string& l) { printed.add(l); }, {});
  });
  // Best effort, volatile: a sample the echo's reader does not see yet is lost. Once our writer
  // has matched it, each sample is written when the echo printed the one before or after 20 ms
  // without (its reader may not have matched our writer yet): a bounded wait on its progress.
  ASSERT_TRUE(states.wait_matched(1, 20.0)) << "the echo's reader never matched";
  unsigned long long k = 0;
  for (; printed.count() < 3 && k < 2000; ++k) {
    narrate_msgs::msg::RobotStates s;
    s.tick(k);
    s.t(k * 0.001);
    s.arm_count(1);
    s.joint_count()[0] = 9;
    for (int j = 0; j < 9; ++j) s.joint_positions()[j] = 0.1 * j;
    s.gripper_width()[0] = 0.08;
    const std::size_t before = printed.count();
    states.write(s);
    printed.wait_beyond(before, std::chrono::milliseconds(20));
  }
  ASSERT_EQ(echoed.get(), 3) << "the echo printed too little after " << k << " samples";
  const std::vector<json>& got = printed.lines;
  EXPECT_LT(got[0]["tick"].get<long>(), got[2]["tick"].get<long>());
  ASSERT_EQ(got[0]["arms"].size(), 1u);
  EXPECT_EQ(got[0]["arms"][0]["joint_positions"].size(), 9u);  // not the 16 of the fixed row
  EXPECT_DOUBLE_EQ(got[0]["arms"][0]["joint_positions"][3].get<double>(), 0.3);
}

TEST(TopicEcho, StopsAfterTheTimeoutWithoutSamples) {
  const long n = introspect::echo_topic({0, unique_partition("quiet")}, "/episode/verdict", 0, 0.3,
                                        [](const std::string&) {}, {});
  EXPECT_EQ(n, 0);
}

TEST(TopicEcho, AnUnknownTopicIsBadInputNamingTheRunTopics) {
  try {
    introspect::echo_topic({0, "x"}, "/robot/sate", 1, 1.0, [](const std::string&) {}, {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("\"/robot/sate\""));
    EXPECT_THAT(e.what(), HasSubstr("/robot/state"));
    EXPECT_THAT(e.what(), HasSubstr("/language/formulation"));
  }
}

TEST(TopicCli, ListsAsJsonAndRejectsBadFlags) {
  const std::string partition = unique_partition("cli");
  dds::Bus bus(bus_in(partition, "test_cli_writer"));
  dds::Writer<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType> plans(
      bus, "/language/plan", dds::TopicKind::Latched);
  testing::CliRun r = testing::run_narrate("topic list --json --wait 1.5 --partition " + partition);
  ASSERT_EQ(r.code, 0) << r.err;
  const json a = json::parse(r.out);
  ASSERT_EQ(a.size(), 1u) << r.out;
  EXPECT_EQ(a[0]["name"], "/language/plan");
  EXPECT_THAT(a[0]["writers"].get<std::vector<std::string>>(), Contains("test_cli_writer"));
  r = testing::run_narrate("topic echo /robot/sate --count 1");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("/robot/sate"));
  r = testing::run_narrate("topic list --wait 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--wait"));
}

}  // namespace
}  // namespace narrate
