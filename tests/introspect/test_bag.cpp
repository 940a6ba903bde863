// narrate bag record|info|play: a run topic's samples kept in a bag (MCAP, rosbag2 sqlite3) and
// written again, byte for byte; the official readers read our MCAP bags; the first narrate bags
// are still read; bags cut off, damaged or left by a killed recorder say where and keep what is
// intact; bad files and paths get errors that name them.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>

#include <narrate_msgs/EpisodePubSubTypes.h>

#include "cli/run_cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/dds/bus.hpp"
#include "narrate/introspect/introspect.hpp"
#include "narrate/nodes/topics.hpp"

namespace narrate {
namespace {

using ::testing::HasSubstr;

std::string unique(const std::string& what) {
  return "test-bag-" + what + "-" + std::to_string(getpid());
}

std::string temp_path(const std::string& what, const std::string& extension = ".mcap") {
  const std::string p = ::testing::TempDir() + unique(what) + extension;
  std::filesystem::remove_all(p);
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

// What a test recording holds: `count` RobotStates (ticks increasing, joint positions q_of) and
// the Plan latched before it started.
constexpr const char* kInstruction = "clean the pan with the sponge";

// Records `count` samples of /robot/state and the latched /language/plan into a new bag at
// `path`; returns how many were recorded.
long record_test_bag(const std::string& path, introspect::BagStorage storage, long count) {
  const std::string from = unique("from-" + std::filesystem::path(path).filename().string());
  dds::Bus source(bus_in(from, "test_source"));
  dds::Writer<narrate_msgs::msg::RobotStates, narrate_msgs::msg::RobotStatesPubSubType> states(
      source, "/robot/state", dds::TopicKind::Stream);
  dds::Writer<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType> plans(
      source, "/language/plan", dds::TopicKind::Latched);
  narrate_msgs::msg::Plan p;
  p.instruction(kInstruction);
  p.tasks({"grasp the sponge", "wipe the pan"});
  plans.write(p);
  introspect::RecordOptions o;
  o.where.partition = from;
  o.topics = {"/robot/state", "/language/plan"};
  o.count = count + 1;
  o.storage = storage;
  auto recorded =
      std::async(std::launch::async, [&] { return introspect::record_bag(path, o, {}); });
  // The plan first (the recorder has it once it acknowledged it), so that the count is of
  // states after it.
  if (!plans.wait_matched(1, 20.0)) ADD_FAILURE() << "the recorder never joined";
  plans.flush(5.0);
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
  return recorded.get();
}

// Plays `path` into a new partition and reads /robot/state there; the ticks that came (the
// joint positions checked against q_of on the way).
std::vector<unsigned long long> play_and_read(const std::string& path, long expected) {
  const std::string to = unique("to-" + std::filesystem::path(path).filename().string());
  dds::Bus sink(bus_in(to, "test_sink"));
  dds::Reader<narrate_msgs::msg::RobotStates, narrate_msgs::msg::RobotStatesPubSubType> got(
      sink, "/robot/state", dds::TopicKind::Stream);
  introspect::Where w;
  w.partition = to;
  auto played = std::async(std::launch::async,
                           [&] { return introspect::play_bag(path, w, 1.0, 1.0, {}, {}); });
  std::vector<unsigned long long> ticks;
  for (long i = 0; i < expected; ++i) {
    const auto s = got.wait_for([](const narrate_msgs::msg::RobotStates&) { return true; }, {},
                                "the bag", 5.0);
    if (!s) break;
    for (int j = 0; j < 7; ++j) EXPECT_EQ(s->joint_positions()[j], q_of(s->tick(), j));
    ticks.push_back(s->tick());
  }
  played.get();
  return ticks;
}

class BagStorage : public ::testing::TestWithParam<introspect::BagStorage> {};

TEST_P(BagStorage, RecordsInfoAndPlaysBackTheSamplesAsTheyCame) {
  const bool mcap = GetParam() == introspect::BagStorage::Mcap;
  const std::string path = temp_path("roundtrip", mcap ? ".mcap" : "");
  ASSERT_EQ(record_test_bag(path, GetParam(), 30), 31);

  const introspect::BagInfo info = introspect::bag_info(path);
  EXPECT_EQ(info.format, mcap ? "mcap" : "rosbag2 sqlite3");
  EXPECT_TRUE(info.problems.empty()) << info.problems.front();
  EXPECT_EQ(info.messages, 31);
  ASSERT_EQ(info.topics.size(), 2u);
  EXPECT_EQ(info.topics[0].name, "/robot/state");
  EXPECT_EQ(info.topics[0].type, "narrate_msgs/msg/RobotStates");
  EXPECT_EQ(info.topics[0].messages, 30);
  EXPECT_EQ(info.topics[1].messages, 1);
  EXPECT_GT(info.duration_s, 0.05);  // 30 samples 3 ms apart
  if (mcap) {
    EXPECT_EQ(info.partition, "test-bag-from-" + std::filesystem::path(path).filename().string() +
                                  "-" + std::to_string(getpid()));
    EXPECT_EQ(info.compression, "zstd");
  }

  // Played into another partition at the recorded pace: a reader there gets the same samples
  // in the same order.
  const auto ticks = play_and_read(path, 30);
  ASSERT_EQ(ticks.size(), 30u);
  EXPECT_TRUE(std::is_sorted(ticks.begin(), ticks.end()));
  std::filesystem::remove_all(path);
}

INSTANTIATE_TEST_SUITE_P(Formats, BagStorage,
                         ::testing::Values(introspect::BagStorage::Mcap,
                                           introspect::BagStorage::Sqlite3),
                         [](const auto& info) {
                           return info.param == introspect::BagStorage::Mcap ? "Mcap" : "Sqlite3";
                         });

// The judge of our MCAP bags: the official readers (tests/npm/read_mcap.mjs: @mcap/core,
// @foxglove/rosmsg, @foxglove/rosmsg2-serialization) decode every sample to what we wrote.
nlohmann::json official_reading(const std::string& path) {
  const std::string modules = std::string(NARRATE_NPM_DIR) + "/node_modules/@mcap/core";
  if (!std::filesystem::exists(modules)) {
    ADD_FAILURE() << "tests/npm/node_modules is missing: run `make npm-deps`";
    return {};
  }
  const testing::CliRun r =
      testing::run_command(std::string("'") + NARRATE_NODE + "' '" + NARRATE_NPM_DIR +
                           "/read_mcap.mjs' '" + path + "' --all");
  if (r.code != 0) {
    ADD_FAILURE() << "read_mcap.mjs failed (" << r.code << "): " << r.err << r.out;
    return {};
  }
  return nlohmann::json::parse(r.out);
}

TEST(Bag, TheOfficialReadersDecodeEveryRecordedSampleToWhatWasWritten) {
  const std::string path = temp_path("official");
  ASSERT_EQ(record_test_bag(path, introspect::BagStorage::Mcap, 20), 21);
  const nlohmann::json j = official_reading(path);
  ASSERT_FALSE(j.empty());
  EXPECT_EQ(j["profile"], "ros2");
  EXPECT_EQ(j["decodeErrorCount"], 0) << j["decodeErrors"].dump();
  EXPECT_EQ(j["indexedMessages"], 21);
  EXPECT_EQ(j["streamedMessages"], 21);
  std::set<std::string> schemas;
  for (const auto& s : j["schemas"]) {
    EXPECT_EQ(s["encoding"], "ros2msg");
    schemas.insert(s["name"].get<std::string>());
  }
  EXPECT_EQ(schemas,
            (std::set<std::string>{"narrate_msgs/msg/RobotStates", "narrate_msgs/msg/Plan"}));
  for (const auto& c : j["channels"]) {
    EXPECT_EQ(c["messageEncoding"], "cdr");
    EXPECT_THAT(c["metadata"]["offered_qos_profiles"].get<std::string>(), HasSubstr("history: 1"));
  }
  const auto& states = j["decoded"]["/robot/state"];
  ASSERT_EQ(states.size(), 20u);
  for (const auto& s : states) {
    const unsigned long long k = std::stoull(s["tick"].get<std::string>());
    ASSERT_EQ(s["joint_positions"].size(), 32u);
    for (int jj = 0; jj < 7; ++jj) EXPECT_EQ(s["joint_positions"][jj].get<double>(), q_of(k, jj));
    EXPECT_EQ(s["joint_count"][0], 7);
  }
  const auto& plan = j["decoded"]["/language/plan"];
  ASSERT_EQ(plan.size(), 1u);
  EXPECT_EQ(plan[0]["instruction"], kInstruction);
  EXPECT_EQ(plan[0]["tasks"][1], "wipe the pan");
  std::filesystem::remove(path);
}

TEST(Bag, ARosbag2BagHasHumblesLayout) {
  const std::string path = temp_path("rosbag2", "");
  ASSERT_EQ(record_test_bag(path, introspect::BagStorage::Sqlite3, 10), 11);
  const std::string name = std::filesystem::path(path).filename().string();
  const YAML::Node info = YAML::LoadFile(path + "/metadata.yaml")["rosbag2_bagfile_information"];
  EXPECT_EQ(info["version"].as<int>(), 5);
  EXPECT_EQ(info["storage_identifier"].as<std::string>(), "sqlite3");
  EXPECT_EQ(info["message_count"].as<int>(), 11);
  EXPECT_EQ(info["relative_file_paths"][0].as<std::string>(), name + "_0.db3");
  ASSERT_EQ(info["topics_with_message_count"].size(), 2u);
  const YAML::Node t = info["topics_with_message_count"][0];
  EXPECT_EQ(t["topic_metadata"]["name"].as<std::string>(), "/robot/state");
  EXPECT_EQ(t["topic_metadata"]["type"].as<std::string>(), "narrate_msgs/msg/RobotStates");
  EXPECT_EQ(t["topic_metadata"]["serialization_format"].as<std::string>(), "cdr");
  // The profile rosbag2 replays with: best effort and volatile, as the stream travels.
  const YAML::Node qos = YAML::Load(t["topic_metadata"]["offered_qos_profiles"].as<std::string>());
  EXPECT_EQ(qos[0]["reliability"].as<int>(), 2);
  EXPECT_EQ(qos[0]["durability"].as<int>(), 2);
  EXPECT_EQ(t["message_count"].as<int>(), 10);
  // The tables ros2 bag reads, and its schema version.
  sqlite3* db = nullptr;
  ASSERT_EQ(
      sqlite3_open_v2((path + "/" + name + "_0.db3").c_str(), &db, SQLITE_OPEN_READONLY, nullptr),
      SQLITE_OK);
  const auto scalar = [&](const char* sql) {
    sqlite3_stmt* q = nullptr;
    std::string v;
    if (sqlite3_prepare_v2(db, sql, -1, &q, nullptr) == SQLITE_OK && sqlite3_step(q) == SQLITE_ROW)
      v = reinterpret_cast<const char*>(sqlite3_column_text(q, 0));
    sqlite3_finalize(q);
    return v;
  };
  EXPECT_EQ(scalar("SELECT schema_version || ' ' || ros_distro FROM schema"), "3 humble");
  EXPECT_EQ(scalar("SELECT COUNT(*) FROM messages"), "11");
  EXPECT_EQ(scalar("SELECT name FROM sqlite_master WHERE name = 'timestamp_idx'"), "timestamp_idx");
  // The first 4 bytes of a sample: the CDR encapsulation (little endian), as ROS 2 writes it.
  EXPECT_EQ(scalar("SELECT hex(substr(data, 1, 4)) FROM messages LIMIT 1"), "00010000");
  sqlite3_close(db);
  std::filesystem::remove_all(path);
}

TEST(Bag, ACutOffMcapBagSaysWhereAndPlaysWhatIsIntact) {
  const std::string path = temp_path("cut");
  ASSERT_EQ(record_test_bag(path, introspect::BagStorage::Mcap, 30), 31);
  const auto size = std::filesystem::file_size(path);
  // One byte short: the footer is broken, every sample is intact.
  std::filesystem::resize_file(path, size - 1);
  introspect::BagInfo info = introspect::bag_info(path);
  ASSERT_EQ(info.problems.size(), 1u);
  EXPECT_THAT(info.problems[0], HasSubstr("offset "));
  EXPECT_THAT(info.problems[0], HasSubstr("31 samples before it are intact"));
  EXPECT_EQ(info.messages, 31);
  testing::CliRun r = testing::run_narrate("bag info " + path);
  EXPECT_EQ(r.code, 1);  // damaged
  EXPECT_THAT(r.out, HasSubstr("damaged: offset "));
  EXPECT_EQ(play_and_read(path, 30).size(), 30u);  // played: all that is intact
  // Cut in the middle (the one chunk): what came before it (the schemas) is read, no sample.
  std::filesystem::resize_file(path, size / 2);
  info = introspect::bag_info(path);
  ASSERT_EQ(info.problems.size(), 1u);
  EXPECT_THAT(info.problems[0], HasSubstr("offset "));
  EXPECT_LT(info.messages, 31);
  EXPECT_EQ(info.topics.size(), 2u);
  std::filesystem::remove(path);
}

TEST(Bag, ADamagedDb3SaysWhichRowAndKeepsTheRowsBeforeIt) {
  const std::string path = temp_path("damaged", "");
  ASSERT_EQ(record_test_bag(path, introspect::BagStorage::Sqlite3, 400), 401);
  const std::string db3 = path + "/" + std::filesystem::path(path).filename().string() + "_0.db3";
  // Overwrite the file's last pages (the last message rows) with garbage.
  const auto size = std::filesystem::file_size(db3);
  {
    std::fstream f(db3, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size - 8192));
    const std::string junk(8192, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  const introspect::BagInfo info = introspect::bag_info(path);
  ASSERT_FALSE(info.problems.empty());
  EXPECT_THAT(info.problems[0], HasSubstr(db3));
  EXPECT_THAT(info.problems[0], HasSubstr("row"));
  EXPECT_LT(info.messages, 401);
  std::filesystem::remove_all(path);
}

TEST(Bag, TheFirstNarrateBagsAreStillRead) {
  // A narrate-bag-1 file as the first recorder wrote it: its meta, topics and messages tables,
  // types by their Fast DDS names of then.
  const std::string path = temp_path("legacy", ".bag");
  narrate_msgs::msg::RobotStates s;
  s.tick(7);
  s.arm_count(1);
  s.joint_count()[0] = 7;
  for (int j = 0; j < 7; ++j) s.joint_positions()[j] = q_of(7, j);
  narrate_msgs::msg::RobotStatesPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&s)());
  ASSERT_TRUE(type.serialize(&s, &payload));
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(
      sqlite3_exec(db,
                   "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT);"
                   "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT UNIQUE, type TEXT);"
                   "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER,"
                   " received_ns INTEGER, data BLOB);"
                   "INSERT INTO meta VALUES('format', 'narrate-bag-1'), ('partition', 'old'),"
                   " ('started', '2026-11-01T10:00:00Z');"
                   "INSERT INTO topics VALUES(1, '/robot/state', 'narrate::msg::RobotStates');",
                   nullptr, nullptr, nullptr),
      SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  sqlite3_prepare_v2(db, "INSERT INTO messages(topic_id, received_ns, data) VALUES(1, ?, ?)", -1,
                     &q, nullptr);
  for (int i = 0; i < 3; ++i) {
    sqlite3_bind_int64(q, 1, 1000000LL * i);
    sqlite3_bind_blob(q, 2, payload.data, static_cast<int>(payload.length), SQLITE_STATIC);
    ASSERT_EQ(sqlite3_step(q), SQLITE_DONE);
    sqlite3_reset(q);
  }
  sqlite3_finalize(q);
  sqlite3_close(db);
  const introspect::BagInfo info = introspect::bag_info(path);
  EXPECT_EQ(info.format, "narrate-bag-1");
  EXPECT_EQ(info.partition, "old");
  EXPECT_EQ(info.messages, 3);
  ASSERT_EQ(info.topics.size(), 1u);
  EXPECT_EQ(info.topics[0].type, "narrate_msgs/msg/RobotStates");  // as the run's topic is now
  EXPECT_NEAR(info.duration_s, 0.002, 1e-12);
  const auto ticks = play_and_read(path, 3);
  EXPECT_EQ(ticks, (std::vector<unsigned long long>{7, 7, 7}));
  std::filesystem::remove(path);
}

// A recorder killed (SIGKILL) mid-run leaves a bag that reads back what it had put on disk.
TEST(Bag, ARecorderKilledMidRunLosesAtMostItsLastHalfSecond) {
  const std::string path = temp_path("killed"), partition = unique("killed");
  dds::Bus source(bus_in(partition, "test_source"));
  dds::Writer<narrate_msgs::msg::Plan, narrate_msgs::msg::PlanPubSubType> plans(
      source, "/language/plan", dds::TopicKind::Events);
  const std::string bin = NARRATE_BIN;
  std::vector<std::string> argv_s = {
      bin, "bag", "record", path, "--topics", "/language/plan", "--partition", partition};
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, bin.c_str(), nullptr, nullptr, argv.data(), environ), 0);
  ASSERT_TRUE(plans.wait_matched(1, 20.0)) << "the recorder never joined";
  // Written until a reading of the file (as it is, while the recorder runs) holds 20 of them.
  long on_disk = 0;
  int written = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (on_disk < 20 && std::chrono::steady_clock::now() < deadline) {
    narrate_msgs::msg::Plan p;
    p.instruction("plan " + std::to_string(written++));
    plans.write(p);
    plans.flush(1.0);
    if (written % 10 == 0 && std::filesystem::exists(path))
      on_disk = introspect::bag_info(path).messages;
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_GE(on_disk, 20) << "the recorder put nothing on disk within 20 s";
  const introspect::BagInfo info = introspect::bag_info(path);
  EXPECT_GE(info.messages, on_disk);  // nothing on disk was lost by the kill
  EXPECT_LE(info.messages, written);
  ASSERT_EQ(info.problems.size(), 1u);  // no summary: where the file ends
  EXPECT_THAT(info.problems[0], HasSubstr("offset "));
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
  EXPECT_EQ(testing::run_narrate("bag record " + path + " --storage zip").code, 2);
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
  // every run topic, recorded or not
  EXPECT_EQ(j["topics"].size(), nodes::run_topics().size());
  EXPECT_EQ(j["format"], "mcap");
  r = testing::run_narrate("bag info /nonexistent.bag");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("/nonexistent.bag"));
  r = testing::run_narrate("bag play " + path + " --rate -1");
  EXPECT_EQ(r.code, 2);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace narrate
