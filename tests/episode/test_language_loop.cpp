// Episodes driven by language: an instruction in, the Task Planner's plan and the Optimization
// Designer's formulations executed in the simulator, the verdict out. Through the offline
// backend, through the real HTTP client against a local OpenAI-compatible server, and from a
// recorded cassette — all three must give the same episode.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "narrate/core/error.hpp"
#include "narrate/dialect/formulation.hpp"
#include "narrate/language/cassette.hpp"
#include "narrate/language/offline_backend.hpp"
#include "narrate/language/openai_backend.hpp"
#include "narrate/runner/episode_plan.hpp"
#include "narrate/runner/in_process.hpp"
#include "narrate/runner/scene_perception.hpp"

// After the Eigen-using headers: httplib.h pulls in <resolv.h>, whose `_res` macro breaks Eigen.
#include "common/png_header.hpp"
#include "language/fake_openai_server.hpp"

namespace narrate::runner {
namespace {

using testing::FakeOpenAiServer;
using ::testing::HasSubstr;
using testing::Reply;

std::string temp(const std::string& name) {
  const auto p = std::filesystem::path(::testing::TempDir()) / name;
  std::filesystem::remove(p);
  return p.string();
}

struct Logged {
  std::vector<std::string> lines;
  std::function<void(const std::string&)> sink() {
    return [this](const std::string& l) { lines.push_back(l); };
  }
  bool has(const std::string& what) const { return count(what) > 0; }
  int count(const std::string& what) const {
    int n = 0;
    for (const auto& l : lines) n += l.find(what) != std::string::npos ? 1 : 0;
    return n;
  }
};

TEST(LanguageLoop, OfflineHttpAndReplayGiveTheSameEpisode) {
  // 1. The offline backend, recorded.
  const std::string cassette = temp("narrate_stack_cassette.jsonl");
  RunOptions o;
  o.task = "stack";
  o.seed = 4;
  language::RecordingBackend recorder(std::make_unique<language::OfflineBackend>(), cassette);
  o.llm = &recorder;
  Logged log;
  o.progress = log.sink();
  const std::uint64_t compiles_before = dialect::compile_count();
  const RunResult offline = run_episode(o);
  const std::uint64_t compiles = dialect::compile_count() - compiles_before;
  ASSERT_TRUE(offline.success) << ::testing::PrintToString(offline.reasons);
  // Compiled once on its way to the Trajectory Generator, by the designer: the Optimization
  // Designer checks syntax only, the executive and the planning stage compile nothing.
  EXPECT_EQ(compiles, static_cast<std::uint64_t>(log.count(" formulation: ")));
  EXPECT_FALSE(offline.collision);
  EXPECT_THAT(offline.designer, HasSubstr("offline"));
  EXPECT_EQ(offline.query, "stack all cubes on top of the blue one");
  EXPECT_GT(offline.plan.size(), 10u);
  EXPECT_TRUE(log.has("plan (offline"));
  EXPECT_TRUE(log.has("formulation: "));

  // 2. The same answers served by an OpenAI-compatible server on loopback, through the real
  // HTTP client: the same requests reach it and the episode is the same to the last bit.
  std::vector<Reply> replies;
  std::vector<nlohmann::json> requests;
  std::ifstream in(cassette);
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    replies.push_back({200, "", j["response"]["content"].get<std::string>()});
    requests.push_back(j["messages"]);
  }
  ASSERT_GT(replies.size(), 5u);
  FakeOpenAiServer server;
  server.script(replies);
  language::OpenAiConfig c;
  c.base_url = server.base_url();
  c.model = "fake-model";
  c.api_key_env = "";
  language::OpenAiBackend http(c);
  o.llm = &http;
  o.progress = nullptr;
  const RunResult served = run_episode(o);
  EXPECT_EQ(served.success, offline.success);
  EXPECT_EQ(served.final_objects, offline.final_objects);
  EXPECT_EQ(served.time_s, offline.time_s);
  EXPECT_THAT(served.designer, HasSubstr("openai:fake-model"));
  const auto seen = server.received();
  ASSERT_EQ(seen.size(), requests.size());
  for (std::size_t i = 0; i < seen.size(); ++i)
    EXPECT_EQ(seen[i].body["messages"], requests[i]) << "request " << i;

  // 3. Replayed from the cassette.
  language::ReplayBackend replay(cassette);
  o.llm = &replay;
  const RunResult replayed = run_episode(o);
  EXPECT_EQ(replayed.final_objects, offline.final_objects);
  EXPECT_EQ(replay.remaining(), 0u);
}

TEST(LanguageLoop, GarbageMathIsACodeFailureAndTheArmHolds) {
  // Bad syntax is retried by the Optimization Designer itself; an answer that parses but does
  // not compile (an unknown function) goes back through the executive's revise step, as an
  // infeasible first solve does, and as it does over DDS where the MPC participant compiles.
  FakeOpenAiServer server;
  server.script({{200, "", "[\"move the gripper 10 cm above the red cube\", \"close_gripper()\"]"},
                 {200, "", "{\"objective\": \"ca.norm_2(x - red_cube.position +* 2)\"}"},
                 {200, "", "{\"objective\": \"ca.nrom_2(x - red_cube.position)\"}"},
                 {200, "", "{\"objective\": \"ca.nrom_2(x - red_cube.position)\"}"}});
  language::OpenAiConfig c;
  c.base_url = server.base_url();
  c.model = "fake-model";
  c.api_key_env = "";
  language::OpenAiBackend http(c);
  RunOptions o;
  o.task = "stack";
  o.llm = &http;
  std::optional<Vec3> start;
  double moved = 0.0;
  o.observe = [&](const sim::Snapshot& s) {
    if (!start) start = s.grippers[0].tcp.position;
    moved = std::max(moved, (s.grippers[0].tcp.position - *start).norm());
  };
  Logged log;
  o.progress = log.sink();
  const RunResult r = run_episode(o);
  EXPECT_FALSE(r.success);
  EXPECT_TRUE(r.code_failure);
  EXPECT_FALSE(r.planning_failure) << "a code failure is not also a planning failure";
  EXPECT_THAT(::testing::PrintToString(r.reasons), HasSubstr("no usable formulation"));
  EXPECT_LT(moved, 0.005) << "the arm holds";
  EXPECT_TRUE(log.has("formulation rejected, asking again: the formulation does not compile"));
  const auto seen = server.received();
  ASSERT_EQ(seen.size(), 4u) << "plan, formulation, its syntax retry, one revision";
  EXPECT_THAT(seen[2].body["messages"].back()["content"].get<std::string>(),
              HasSubstr("Your answer was rejected"));
  EXPECT_THAT(seen[3].body["messages"].back()["content"].get<std::string>(),
              HasSubstr("The controller could not use this formulation: the formulation does not "
                        "compile: objective"));
  EXPECT_THAT(seen[3].body["messages"].back()["content"].get<std::string>(), HasSubstr("nrom_2"));
}

TEST(LanguageLoop, AnInstructionTheOfflinePlannerCannotReadIsAnError) {
  language::OfflineBackend offline;
  RunOptions o;
  // A kitchen task's judge has fixed criteria, so the query reaches the planner, which cannot
  // read it and says it is no LLM.
  o.task = "clean";
  o.query = "juggle the sponge over the pan";
  o.llm = &offline;
  EXPECT_THROW(run_episode(o), language::LlmError);
  // A cube task's judge needs the query's answer: the judge refuses it first, naming itself.
  o.task = "stack";
  o.query = "juggle the red cube on top of the blue one";
  try {
    run_episode(o);
    ADD_FAILURE() << "an unreadable stack query ran";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("stack task's judge cannot read its query"));
  }
}

TEST(LanguageLoop, FeedbackReachesTheDesignerAndThePlanner) {
  language::OfflineBackend offline;
  RunOptions o;
  o.task = "stack";
  o.seed = 2;
  o.llm = &offline;
  o.feedback = {parse_feedback("1.0:od:go half as fast"), parse_feedback("4:tp:stop")};
  Logged log;
  o.progress = log.sink();
  const RunResult r = run_episode(o);
  EXPECT_TRUE(log.has("feedback to the Optimization Designer: go half as fast"));
  EXPECT_TRUE(log.has("reformulated after: go half as fast"));
  EXPECT_TRUE(log.has("feedback to the Task Planner: stop"));
  EXPECT_TRUE(log.has("stay where you are"));
  EXPECT_FALSE(r.success) << "the person stopped the stacking";
  EXPECT_EQ(r.plan.back(), "stay where you are");
}

// The images a cassette line's messages show, one count per message.
std::vector<std::size_t> images_per_message(const nlohmann::json& line) {
  std::vector<std::size_t> n;
  for (const auto& m : line["messages"]) n.push_back(m.contains("images") ? m["images"].size() : 0);
  return n;
}

TEST(LanguageLoop, AVisionRunShowsTheTaskPlannerTheCameraAndReplays) {
  const std::string cassette = temp("narrate_vision_cassette.jsonl");
  RunOptions o;
  o.task = "stack";
  o.seed = 2;
  o.vision = true;
  o.feedback = {parse_feedback("4:tp:stop")};
  language::RecordingBackend recorder(std::make_unique<language::OfflineBackend>(), cassette);
  o.llm = &recorder;
  const RunResult seen = run_episode(o);
  EXPECT_EQ(seen.plan.back(), "stay where you are");

  // The plan and the re-plan show an image each; the Optimization Designer none.
  std::vector<nlohmann::json> tp, od;
  std::ifstream in(cassette);
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    (j["purpose"] == "tp" ? tp : od).push_back(j);
  }
  ASSERT_EQ(tp.size(), 2u);
  ASSERT_FALSE(od.empty());
  EXPECT_THAT(tp[0]["messages"][0]["content"].get<std::string>(),
              HasSubstr("front camera's current image"));
  EXPECT_EQ(images_per_message(tp[0]), (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(images_per_message(tp[1]), (std::vector<std::size_t>{0, 1, 0, 1}));
  const auto& first = tp[0]["messages"][1]["images"][0];
  const auto& later = tp[1]["messages"][3]["images"][0];
  EXPECT_EQ(first["mime_type"], "image/png");
  EXPECT_GT(first["bytes"].get<std::size_t>(), 100000u);
  EXPECT_NE(first["fnv1a64"], later["fnv1a64"]) << "the re-plan shows the scene as it is then";
  for (const auto& j : od)
    for (std::size_t n : images_per_message(j)) EXPECT_EQ(n, 0u);

  // The same seed renders the same images: the run replays from its cassette.
  language::ReplayBackend replay(cassette);
  o.llm = &replay;
  const RunResult replayed = run_episode(o);
  EXPECT_EQ(replayed.final_objects, seen.final_objects);
  EXPECT_EQ(replay.remaining(), 0u);
  // Without vision the Task Planner is asked something else.
  language::ReplayBackend blind(cassette);
  o.llm = &blind;
  o.vision = false;
  EXPECT_THROW(run_episode(o), language::LlmError);
}

TEST(LanguageLoop, TheFrontCamerasImageIsShownAsAPngOrRefusedNamingWhy) {
  // A camera's image as the wire carries it: rgb8 or bgr8, rows possibly padded.
  perception::ColorImage rgb;
  rgb.width = 4;
  rgb.height = 3;
  rgb.step = 16;  // 12 bytes of pixels and 4 of padding a row
  rgb.data.assign(static_cast<std::size_t>(rgb.step) * rgb.height, 0);
  for (int v = 0; v < rgb.height; ++v)
    for (int u = 0; u < rgb.width; ++u) {
      std::uint8_t* p = &rgb.data[static_cast<std::size_t>(v) * rgb.step + 3 * u];
      p[0] = static_cast<std::uint8_t>(60 * u), p[1] = static_cast<std::uint8_t>(80 * v), p[2] = 7;
    }
  const language::ChatImage png = runner::chat_image_of(rgb);
  EXPECT_EQ(png.mime_type, "image/png");
  const auto size = testing::png_size(png.bytes);
  ASSERT_TRUE(size);
  EXPECT_EQ(size->width, 4u);
  EXPECT_EQ(size->height, 3u);
  // The same picture sent blue first is the same PNG.
  perception::ColorImage bgr = rgb;
  bgr.encoding = "bgr8";
  for (int v = 0; v < bgr.height; ++v)
    for (int u = 0; u < bgr.width; ++u)
      std::swap(bgr.data[static_cast<std::size_t>(v) * bgr.step + 3 * u],
                bgr.data[static_cast<std::size_t>(v) * bgr.step + 3 * u + 2]);
  EXPECT_EQ(runner::chat_image_of(bgr).bytes, png.bytes);
  // Another encoding, or fewer bytes than the size says: refused, saying which.
  perception::ColorImage mono = rgb;
  mono.encoding = "mono8";
  EXPECT_THAT([&] { runner::chat_image_of(mono); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("mono8")));
  perception::ColorImage cut = rgb;
  cut.data.resize(cut.data.size() - 8);
  EXPECT_THAT([&] { runner::chat_image_of(cut); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("fewer bytes")));
}

TEST(LanguageLoop, FeedbackSpecificationsAreChecked) {
  const Feedback f = parse_feedback("2.5:od:go twice as fast");
  EXPECT_DOUBLE_EQ(f.at_s, 2.5);
  EXPECT_FALSE(f.to_task_planner);
  EXPECT_EQ(f.text, "go twice as fast");
  EXPECT_EQ(parse_feedback("0:tp:a: b").text, "a: b");
  for (const char* bad :
       {"go faster", "x:od:faster", "-1:od:faster", "2:me:faster", "2:od:  ", "nan:tp:x"}) {
    try {
      parse_feedback(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(bad));
    }
  }
}

}  // namespace
}  // namespace narrate::runner
