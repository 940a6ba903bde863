// narrate viz over DDS: a run's samples reach the official Foxglove client (tests/npm/
// viz_client.mjs: @foxglove/ws-protocol, decoded with @foxglove/rosmsg2-serialization) as the
// values the writers wrote, every run topic advertised with its ROS 2 schema.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <future>
#include <nlohmann/json.hpp>

#include <narrate_msgs/EpisodePubSubTypes.h>

#include "cli/run_cli.hpp"
#include "narrate/dds/bus.hpp"
#include "narrate/introspect/introspect.hpp"
#include "narrate/nodes/topics.hpp"

namespace narrate {
namespace {

// The live view of one partition on a free port, on its own thread.
class LiveView {
 public:
  explicit LiveView(const std::string& partition) {
    introspect::VizOptions o;
    o.where.partition = partition;
    o.port = 0;
    std::promise<int> port;
    auto listening = port.get_future();
    served_ = std::async(std::launch::async, [this, o, p = std::move(port)]() mutable {
      return introspect::serve_viz(
          o, [&p](int n) { p.set_value(n); }, [this] { return stop_.load(); });
    });
    if (listening.wait_for(std::chrono::seconds(20)) == std::future_status::ready)
      port_ = listening.get();
  }
  ~LiveView() { stop(); }
  int port() const { return port_; }
  introspect::VizReport stop() {
    stop_ = true;
    if (served_.valid()) report_ = served_.get();
    return report_;
  }

 private:
  std::atomic<bool> stop_{false};
  int port_ = 0;
  std::future<introspect::VizReport> served_;
  introspect::VizReport report_;
};

// The official client (tests/npm/viz_client.mjs) on the view's port, with `args`; what it printed.
testing::CliRun foxglove_client(int port, const std::string& args) {
  return testing::run_command(std::string("'") + NARRATE_NODE + "' '" + NARRATE_NPM_DIR +
                              "/viz_client.mjs' --url ws://127.0.0.1:" + std::to_string(port) +
                              " " + args);
}

TEST(Viz, TheFoxgloveClientGetsTheRunsSamplesAsWritten) {
  ASSERT_TRUE(std::filesystem::exists(std::string(NARRATE_NPM_DIR) + "/node_modules/@foxglove"))
      << "tests/npm/node_modules is missing: run `make npm-deps`";
  const std::string partition = "test-viz-" + std::to_string(getpid());
  LiveView view(partition);
  ASSERT_GT(view.port(), 0) << "the live view never listened";
  dds::BusOptions b;
  b.partition = partition;
  b.name = "test_source";
  dds::Bus source(b);
  dds::Writer<narrate_msgs::msg::RobotStates, narrate_msgs::msg::RobotStatesPubSubType> states(
      source, "/robot/state", dds::TopicKind::Stream);
  dds::Writer<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType> plans(
      source, "/language/plan", dds::TopicKind::Latched);
  narrate_msgs::msg::Plan p;
  p.instruction("stack the cubes");
  plans.write(p);
  auto client = std::async(std::launch::async, [&] {
    return foxglove_client(view.port(),
                           "--subscribe /robot/state,/language/plan --count 1 --digest");
  });
  // Written until the client has what it wants (best effort: a sample may come before it
  // subscribed, which is why it is written again).
  for (unsigned long long k = 0;
       client.wait_for(std::chrono::milliseconds(5)) != std::future_status::ready && k < 20000;
       ++k) {
    narrate_msgs::msg::RobotStates s;
    s.tick(k);
    s.arm_count(1);
    s.joint_count()[0] = 7;
    s.joint_positions()[2] = 0.25 + 1e-3 * static_cast<double>(k);
    states.write(s);
    if (k % 50 == 0) plans.write(p);  // a latched topic is read as its readers read it
  }
  const testing::CliRun r = client.get();
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(r.out);
  // Every run topic is advertised with its ROS 2 schema.
  std::set<std::string> advertised;
  for (const auto& c : j["channels"]) {
    advertised.insert(c["topic"].get<std::string>());
    EXPECT_EQ(c["encoding"], "cdr");
    EXPECT_EQ(c["schemaEncoding"], "ros2msg");
  }
  EXPECT_EQ(advertised.size(), nodes::run_topics().size());
  const auto& got = j["messages"]["/robot/state"][0]["message"];
  const double k = std::stod(got["tick"].get<std::string>());
  EXPECT_EQ(got["joint_positions"]["head"][2].get<double>(), 0.25 + 1e-3 * k);
  EXPECT_EQ(j["messages"]["/language/plan"][0]["message"]["instruction"], "stack the cubes");
  const introspect::VizReport report = view.stop();
  EXPECT_GE(report.sent, 2);
  EXPECT_EQ(report.protocol_errors, 0);
}

// A whole run (the Stack launch) seen live: the viewers' topics arrive decoded.
TEST(Viz, AViewerOfARunGetsItsJointStatesAndSceneMarkers) {
  ASSERT_TRUE(std::filesystem::exists(std::string(NARRATE_NPM_DIR) + "/node_modules/@foxglove"))
      << "tests/npm/node_modules is missing: run `make npm-deps`";
  const std::string partition = "test-viz-run-" + std::to_string(getpid());
  LiveView view(partition);
  ASSERT_GT(view.port(), 0) << "the live view never listened";
  auto client = std::async(std::launch::async, [&] {
    return foxglove_client(view.port(),
                           "--subscribe /joint_states,/scene/markers --count 40 --digest"
                           " --timeout-ms 120000");
  });
  // The run goes on for seconds of joint states at 100 Hz and markers at every MPC tick: the
  // client subscribes long before it ends.
  const testing::CliRun run =
      testing::run_narrate("launch " + std::string(NARRATE_SOURCE_DIR) +
                           "/components/launch/stack.yaml --partition " + partition);
  ASSERT_EQ(run.code, 0) << run.err;
  const testing::CliRun r = client.get();
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(r.out);
  const auto& joints = j["messages"]["/joint_states"];
  ASSERT_EQ(joints.size(), 40u);
  EXPECT_EQ(joints[0]["message"]["name"][0], "panda_joint1");
  EXPECT_EQ(joints[0]["message"]["header"]["frame_id"], "");
  EXPECT_EQ(joints[0]["message"]["name"].size(), joints[0]["message"]["position"].size());
  std::set<std::string> namespaces;
  for (const auto& m : j["messages"]["/scene/markers"])
    for (const auto& marker : m["message"]["markers"]) namespaces.insert(marker["ns"]);
  EXPECT_TRUE(namespaces.count("objects") && namespaces.count("plan/arm"))
      << "objects and plans are not both among " << ::testing::PrintToString(namespaces);
}

// The view reads a topic only while a client wants it: watched by nobody it costs the run
// nothing, and a latched topic's reader starts with the current value.
TEST(Viz, ATopicIsReadOnlyWhileAClientIsSubscribedToIt) {
  const std::string partition = "test-viz-lazy-" + std::to_string(getpid());
  LiveView view(partition);
  ASSERT_GT(view.port(), 0);
  dds::BusOptions b;
  b.partition = partition;
  b.name = "test_source";
  dds::Bus source(b);
  dds::Writer<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType> plans(
      source, "/language/plan", dds::TopicKind::Latched);
  narrate_msgs::msg::Plan p;
  p.instruction("written once, before anyone watched");
  plans.write(p);
  const auto viz_reads = [&](const std::string& topic) {
    for (const auto& t : introspect::discover_topics({0, partition}, 1.0))
      if (t.name == topic && t.readers.count("narrate_viz")) return true;
    return false;
  };
  EXPECT_FALSE(viz_reads("/language/plan"));
  const testing::CliRun r =
      foxglove_client(view.port(), "--subscribe /language/plan --count 1 --timeout-ms 20000");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["messages"]["/language/plan"][0]["message"]["instruction"],
            "written once, before anyone watched");
  // The client left: the reader closes again.
  EXPECT_FALSE(viz_reads("/language/plan"));
}

TEST(Viz, ATakenPortIsAnInputErrorNamingIt) {
  const std::string partition = "test-viz-port-" + std::to_string(getpid());
  LiveView first(partition);
  ASSERT_GT(first.port(), 0);
  const testing::CliRun r = testing::run_narrate("viz --port " + std::to_string(first.port()) +
                                                 " --partition " + partition);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr(std::to_string(first.port())));
}

}  // namespace
}  // namespace narrate
