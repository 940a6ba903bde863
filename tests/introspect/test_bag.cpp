// narrate bag record|info|play: a run topic's samples kept in a file and written again, byte
// for byte; bad files and paths get errors that name them.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>

#include <narrate_msgs/EpisodePubSubTypes.h>

#include "cli/run_cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/dds/bus.hpp"
#include "narrate/introspect/introspect.hpp"

namespace narrate {
namespace {

using ::testing::HasSubstr;

std::string unique(const std::string& what) {
  return "test-bag-" + what + "-" + std::to_string(getpid());
}

std::string temp_path(const std::string& what) {
  const std::string p = ::testing::TempDir() + unique(what) + ".bag";
  std::filesystem::remove(p);
  return p;
}

dds::BusOptions bus_in(const std::string& partition, const std::string& name) {
  dds::BusOptions b;
  b.partition = partition;
  b.name = name;
  return b;
}

// The joint position a test writer puts at tick k, joint j.
double q_of(unsigned long long k, int j) { return 1e-3 * static_cast<double>(k) + 0.1 * j; }

TEST(Bag, RecordsInfoAndPlaysBackTheSamplesAsTheyCame) {
  const std::string path = temp_path("roundtrip"), from = unique("from"), to = unique("to");
  dds::Bus source(bus_in(from, "test_source"));
  dds::Writer<narrate_msgs::msg::RobotStates, narrate_msgs::msg::RobotStatesPubSubType> states(
      source, "/robot/state", dds::TopicKind::Stream);
  introspect::RecordOptions o;
  o.where.partition = from;
  o.topics = {"/robot/state"};
  o.count = 30;
  auto recorded =
      std::async(std::launch::async, [&] { return introspect::record_bag(path, o, {}); });
  // Best effort, volatile: written every 3 ms until the recorder has what it wants.
  for (unsigned long long k = 0;
       recorded.wait_for(std::chrono::milliseconds(3)) != std::future_status::ready; ++k) {
    narrate_msgs::msg::RobotStates s;
    s.tick(k);
    s.arm_count(1);
    s.joint_count()[0] = 7;
    for (int j = 0; j < 7; ++j) s.joint_positions()[j] = q_of(k, j);
    states.write(s);
  }
  ASSERT_EQ(recorded.get(), 30);

  const introspect::BagInfo info = introspect::bag_info(path);
  EXPECT_EQ(info.partition, from);
  EXPECT_EQ(info.messages, 30);
  ASSERT_EQ(info.topics.size(), 1u);
  EXPECT_EQ(info.topics[0].name, "/robot/state");
  EXPECT_EQ(info.topics[0].type, "narrate_msgs/msg/RobotStates");
  EXPECT_EQ(info.topics[0].messages, 30);
  EXPECT_GT(info.duration_s, 0.05);  // 30 samples 3 ms apart

  // Played into another partition at the recorded pace: a reader there gets the same samples
  // in the same order.
  dds::Bus sink(bus_in(to, "test_sink"));
  dds::Reader<narrate_msgs::msg::RobotStates, narrate_msgs::msg::RobotStatesPubSubType> got(
      sink, "/robot/state", dds::TopicKind::Stream);
  introspect::Where w;
  w.partition = to;
  auto played = std::async(std::launch::async,
                           [&] { return introspect::play_bag(path, w, 1.0, 1.0, {}, {}); });
  long long prev = -1;
  for (int i = 0; i < 30; ++i) {
    const auto s = got.wait_for([](const narrate_msgs::msg::RobotStates&) { return true; }, {},
                                "the bag", 5.0);
    ASSERT_TRUE(s);
    EXPECT_GT(static_cast<long long>(s->tick()), prev);
    prev = static_cast<long long>(s->tick());
    EXPECT_EQ(s->joint_count()[0], 7u);
    for (int j = 0; j < 7; ++j) EXPECT_EQ(s->joint_positions()[j], q_of(s->tick(), j));
  }
  EXPECT_EQ(played.get(), 30);
  std::filesystem::remove(path);
}

TEST(Bag, BadFilesAndPathsAreInputErrorsNamingThem) {
  EXPECT_THAT([] { introspect::bag_info("/nonexistent/x.bag"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("/nonexistent/x.bag: no such file")));
  const std::string text = temp_path("text");
  std::ofstream(text) << "not a database";
  EXPECT_THAT([&] { introspect::bag_info(text); },
              ::testing::ThrowsMessage<InputError>(HasSubstr(text)));
  // A recording never overwrites a file, nor records a topic that is not a run's.
  introspect::RecordOptions o;
  o.where.partition = unique("bad");
  EXPECT_THAT([&] { introspect::record_bag(text, o, {}); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("exists")));
  o.topics = {"/robot/sate"};
  EXPECT_THAT([&] { introspect::record_bag(temp_path("typo"), o, {}); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("\"/robot/sate\"")));
  o.topics = {};
  EXPECT_THAT([&] { introspect::record_bag("/nonexistent/dir/x.bag", o, {}); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("/nonexistent/dir/x.bag")));
  std::filesystem::remove(text);
}

TEST(Bag, TheCliRecordsForADurationAndSaysWhatTheBagHolds) {
  const std::string path = temp_path("cli"), partition = unique("cli");
  dds::Bus source(bus_in(partition, "test_source"));
  dds::Writer<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType> plans(
      source, "/language/plan", dds::TopicKind::Latched);
  narrate_msgs::msg::Plan p;
  p.instruction("clean the pan with the sponge");
  plans.write(p);
  testing::CliRun r =
      testing::run_narrate("bag record " + path + " --duration 1.5 --partition " + partition);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("recorded 1 samples"));
  r = testing::run_narrate("bag info " + path + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["messages"], 1);
  EXPECT_EQ(j["partition"], partition);
  // every run topic, recorded or not: the cell's 2, the pipeline's 14, the cameras' 2 x 4
  // (colour, depth, info, calibration), perception's 5 (with the cell it looks for)
  EXPECT_EQ(j["topics"].size(), 29u);
  r = testing::run_narrate("bag info /nonexistent.bag");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("/nonexistent.bag"));
  r = testing::run_narrate("bag play " + path + " --rate -1");
  EXPECT_EQ(r.code, 2);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace narrate
