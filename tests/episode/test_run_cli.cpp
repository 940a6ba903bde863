// `narrate run` as users call it: a scripted plan in, progress and the verdict out; bad input
// named with exit code 2; --vision against a local OpenAI-compatible server.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "cli/run_cli.hpp"
#include "common/png_header.hpp"
#include "language/fake_openai_server.hpp"

namespace narrate {
namespace {

using nlohmann::json;
using testing::CliRun;
using ::testing::HasSubstr;
using ::testing::Not;

const std::string kPlans = std::string(NARRATE_SOURCE_DIR) + "/prompts/plans/";

// The last stdout line as JSON (the verdict); nullopt when it is not one.
std::optional<json> last_line(const std::string& out) {
  const auto end = out.find_last_not_of('\n');
  if (end == std::string::npos) return std::nullopt;
  const auto start = out.rfind('\n', end);
  const std::string line = out.substr(start == std::string::npos ? 0 : start + 1, end - start);
  if (!json::accept(line)) return std::nullopt;
  return json::parse(line);
}

TEST(RunCli, APyramidEpisodeSucceedsAndEndsWithTheVerdict) {
  const CliRun r =
      testing::run_narrate("run --task pyramid --seed 3 --plan " + kPlans + "pyramid.json --json");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_THAT(r.out, HasSubstr("step 1/"));
  EXPECT_THAT(r.out, HasSubstr("plan finished"));
  const std::optional<json> v_line = last_line(r.out);
  ASSERT_TRUE(v_line) << r.out;
  const json& v = *v_line;
  EXPECT_TRUE(v["success"]);
  for (const char* key : {"collision", "planning_failure", "code_failure"})
    EXPECT_FALSE(v[key]) << key;
  EXPECT_GT(v["time_s"].get<double>(), 3.0);
  EXPECT_GT(v["ee_distance_m"].get<double>(), 0.5);
  EXPECT_EQ(v["final_objects"].size(), 4u);
  EXPECT_EQ(v["final_objects"]["blue_cube"].size(), 3u);
  EXPECT_GT(v["mpc"]["solves"].get<int>(), 50);
  EXPECT_LT(v["tracking_rms_mm"].get<double>(), 5.0);
}

// The second arm model: only the description differs, so the same command drives it. (Stack
// seed 1 failed while the gripper's fingers were driven each on its own: the held cubes drifted
// 2 cm off the tool centre.)
TEST(RunCli, AnotherArmModelTakesThePandasPlace) {
  const CliRun r = testing::run_narrate("run --task stack --seed 1 --robot ur5e --json --quiet");
  EXPECT_EQ(r.code, 0) << r.err;
  const std::optional<json> v = last_line(r.out);
  ASSERT_TRUE(v) << r.out;
  EXPECT_TRUE((*v)["success"]) << v->dump();
  EXPECT_TRUE((*v)["ee_distance_per_arm_m"].contains("ur5e")) << v->dump();
  EXPECT_LT((*v)["tracking_rms_mm"].get<double>(), 5.0);
  const CliRun bad = testing::run_narrate("run --task pyramid --robot kuka");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("(panda, ur5e)"));
}

TEST(RunCli, ATruncatedEpisodeFailsWithExitOneAndSaysWhy) {
  const CliRun r = testing::run_narrate("run --task stack --plan " + kPlans +
                                        "stack.json --time-limit 2 --json --quiet");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("step 1/")));  // --quiet
  const std::optional<json> v_line = last_line(r.out);
  ASSERT_TRUE(v_line) << r.out;
  const json& v = *v_line;
  EXPECT_FALSE(v["success"]);
  EXPECT_TRUE(v["planning_failure"]);
  EXPECT_THAT(v["reasons"].dump(), HasSubstr("time limit"));
}

TEST(RunCli, BadInputIsNamedWithExitTwo) {
  CliRun r = testing::run_narrate("run --task stak --plan " + kPlans + "stack.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("stak"));
  r = testing::run_narrate("run --task stack --plan /nonexistent/plan.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("/nonexistent/plan.json"));
  r = testing::run_narrate("run --task stack --llm psychic");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("psychic"));
  r = testing::run_narrate("run --task stack --llm replay");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--cassette"));
  r = testing::run_narrate("run --task stack --feedback 'soon:od:faster'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("soon"));
  r = testing::run_narrate("run --task stack --query 'juggle the red cube on top of the blue one'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("judge cannot read its query"));
  r = testing::run_narrate("run --task clean --query 'juggle the sponge over the pan'");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("not an LLM"));
  // A two-arm plan for a one-arm task: the arm names do not fit.
  r = testing::run_narrate("run --task stack --plan " + kPlans + "steak_lift.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("tasks[0]"));
  const auto bad = std::filesystem::path(::testing::TempDir()) / "narrate_bad_plan.json";
  std::ofstream(bad)
      << R"j({"tasks": [{"text": "open_gripper()"}, {"text": "up", "od": {"objective": "ca.norm_2(x - )"}}]})j";
  r = testing::run_narrate("run --task stack --plan " + bad.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("tasks[1].od"));
  EXPECT_THAT(r.err, HasSubstr("objective"));
}

TEST(RunCli, AnInstructionDrivesTheEpisodeAndARecordingReplaysIt) {
  const auto cassette = std::filesystem::path(::testing::TempDir()) / "narrate_cli_l.jsonl";
  std::filesystem::remove(cassette);
  const CliRun r = testing::run_narrate(
      "run --task l --seed 5 --query 'write the letter L flat on the table with the red cube at "
      "the corner' "
      "--record-llm " +
      cassette.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_THAT(r.out, HasSubstr("plan (offline"));
  EXPECT_THAT(r.out, HasSubstr("formulation: "));
  const std::optional<json> v_line = last_line(r.out);
  ASSERT_TRUE(v_line) << r.out;
  const json& v = *v_line;
  EXPECT_TRUE(v["success"]);
  EXPECT_EQ(v["query"], "write the letter L flat on the table with the red cube at the corner");
  EXPECT_GT(v["plan"].size(), 10u);
  ASSERT_TRUE(std::filesystem::exists(cassette));
  const CliRun again = testing::run_narrate(
      "run --task l --seed 5 --query 'write the letter L flat on the table with the red cube at "
      "the corner' "
      "--llm replay --cassette " +
      cassette.string() + " --json --quiet");
  ASSERT_EQ(again.code, 0) << again.err;
  const std::optional<json> w_line = last_line(again.out);
  ASSERT_TRUE(w_line) << again.out;
  const json& w = *w_line;
  EXPECT_EQ(w["final_objects"], v["final_objects"]);
  EXPECT_THAT(w["designer"].get<std::string>(), HasSubstr("replay"));
  // A different seed asks different questions: the cassette says where they differ.
  const CliRun other = testing::run_narrate("run --task l --seed 6 --llm replay --cassette " +
                                            cassette.string() + " --json --quiet");
  EXPECT_EQ(other.code, 2);
  EXPECT_THAT(other.err, HasSubstr("exchange 1"));
}

TEST(RunCli, TheOfflinePlannerCleansThePanAndCooksTheSteak) {
  for (const char* task : {"clean", "steak"}) {
    const CliRun r =
        testing::run_narrate(std::string("run --task ") + task + " --seed 6 --json --quiet");
    ASSERT_EQ(r.code, 0) << task << ": " << r.err << r.out;
    const std::optional<json> v_line = last_line(r.out);
    ASSERT_TRUE(v_line) << r.out;
    const json& v = *v_line;
    EXPECT_TRUE(v["success"]) << task;
    EXPECT_FALSE(v["collision"]) << task;
  }
  // Move Wet is planned and run; the judge's drip limit is not met yet (see the README).
  const CliRun w = testing::run_narrate("run --task wet --seed 1 --json --quiet");
  EXPECT_NE(w.code, 2) << w.err;
  const std::optional<json> v_line = last_line(w.out);
  ASSERT_TRUE(v_line) << w.out;
  const json& v = *v_line;
  EXPECT_THAT(v["plan"].dump(), HasSubstr("sink"));
  EXPECT_FALSE(v["code_failure"]);
}

TEST(RunCli, WithPerceptionThePlanIsMadeOnTheCamerasEstimate) {
  // A whole Stack episode on the estimate: the cubes are found, stacked, and the figures say how
  // well they were seen.
  const CliRun r = testing::run_narrate("run --task stack --seed 2 --perception --json --quiet");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const std::optional<json> v = last_line(r.out);
  ASSERT_TRUE(v) << r.out;
  EXPECT_TRUE((*v)["success"]) << (*v)["reasons"].dump();
  ASSERT_TRUE(v->contains("perception")) << v->dump();
  const json& p = (*v)["perception"];
  EXPECT_EQ(p["planned_on"], "estimated");
  // Two cameras at 10 Hz over the episode's sim time (tick 0 included).
  const double t = (*v)["time_s"].get<double>();
  EXPECT_GE(p["frames"].get<long>(), 2 * static_cast<long>(t * 10));
  EXPECT_EQ(p["rejected_frames"], 0);
  EXPECT_GT(p["position_error_samples"].get<long>(), 100);
  EXPECT_LT(p["position_error_mm_median"].get<double>(), 2.0);
  // The cubes' yaw, modulo 90 deg.
  EXPECT_GT(p["yaw_error_deg_median"].get<double>(), 0.0);
  EXPECT_LT(p["yaw_error_deg_median"].get<double>(), 2.0);
  EXPECT_GE(p["yaw_error_deg_max"].get<double>(), p["yaw_error_deg_median"].get<double>());
  EXPECT_EQ(p["calibration"].size(), 2u);
}

TEST(RunCli, PerceptionFlagsAreCheckedTogether) {
  for (const char* flags : {"--scene estimated", "--scene truth --perception",
                            "--calibration /nonexistent.yaml", "--perception --stale-after 0"}) {
    const CliRun r = testing::run_narrate(std::string("run --task stack --quiet ") + flags);
    EXPECT_EQ(r.code, 2) << flags << ": " << r.err;
  }
  const CliRun missing =
      testing::run_narrate("run --task stack --quiet --perception --calibration /nonexistent.yaml");
  EXPECT_EQ(missing.code, 2);
  EXPECT_THAT(missing.err, HasSubstr("/nonexistent.yaml"));
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Base64 (RFC 4648) decoded; the test's own, so the client's encoder is checked independently.
std::vector<std::uint8_t> from_base64(const std::string& text) {
  static const std::string kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::uint8_t> out;
  std::uint32_t bits = 0;
  int have = 0;
  for (const char c : text) {
    if (c == '=') break;
    const auto v = kAlphabet.find(c);
    if (v == std::string::npos) return {};
    bits = (bits << 6) | static_cast<std::uint32_t>(v);
    if ((have += 6) >= 8) out.push_back(static_cast<std::uint8_t>(bits >> (have -= 8)));
  }
  return out;
}

TEST(RunCli, VisionShowsTheFrontCameraToTheTaskPlannerOnly) {
  testing::FakeOpenAiServer server;
  const std::string od =
      read_file(std::string(NARRATE_SOURCE_DIR) + "/tests/fixtures/od_above_blue.json");
  ASSERT_THAT(od, HasSubstr("objective"));
  server.script(
      {{200, "", R"(["move the gripper 10 cm above the blue cube avoiding the other cubes"])"},
       {200, "", od}},
      /*repeat_last=*/true);
  const CliRun r = testing::run_narrate(
      "run --task stack --seed 2 --vision --llm openai --model fake-model --base-url " +
      server.base_url() + " --api-key-env NARRATE_TEST_NO_KEY --time-limit 1 --json --quiet");
  EXPECT_EQ(r.code, 1) << r.err << r.out;  // one motion is no stack: the judge says no
  const auto seen = server.received();
  ASSERT_GE(seen.size(), 2u) << r.err;

  // The Task Planner's request: its prompt says what the image is; the instruction's message
  // is one text part and one image part, a 640x480 PNG as a data URL.
  const json& tp = seen[0].body["messages"];
  ASSERT_EQ(tp.size(), 2u);
  EXPECT_THAT(tp[0]["content"].get<std::string>(), HasSubstr("front camera's current image"));
  const json& parts = tp[1]["content"];
  ASSERT_TRUE(parts.is_array()) << parts.dump().substr(0, 300);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0]["type"], "text");
  EXPECT_THAT(parts[0]["text"].get<std::string>(), HasSubstr("Instruction: "));
  EXPECT_EQ(parts[1]["type"], "image_url");
  const std::string url = parts[1]["image_url"]["url"];
  const std::string prefix = "data:image/png;base64,";
  ASSERT_EQ(url.rfind(prefix, 0), 0u) << url.substr(0, 40);
  const std::vector<std::uint8_t> png = from_base64(url.substr(prefix.size()));
  const auto size = testing::png_size(png);
  ASSERT_TRUE(size) << "not a PNG: " << url.substr(0, 60);
  EXPECT_EQ(size->width, 640u);
  EXPECT_EQ(size->height, 480u);
  EXPECT_GT(png.size(), 100000u) << "a noisy camera image compresses little";

  // The Optimization Designer's requests show no image and say nothing of one.
  for (std::size_t i = 1; i < seen.size(); ++i)
    for (const json& m : seen[i].body["messages"]) {
      ASSERT_TRUE(m["content"].is_string()) << "request " << i;
      EXPECT_THAT(m["content"].get<std::string>(), Not(HasSubstr("front camera"))) << i;
    }

  // Without a language model there is no one to show the image to.
  const CliRun plan_file =
      testing::run_narrate("run --task stack --vision --plan " + kPlans + "stack.json");
  EXPECT_EQ(plan_file.code, 2);
  EXPECT_THAT(plan_file.err, HasSubstr("--vision"));
}

TEST(RunCli, BenchWritesTheTablesOfThePaper) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "narrate_bench_test";
  std::filesystem::remove_all(dir);
  const CliRun r =
      testing::run_narrate("bench --tasks stack,pyramid --runs 2 --seed 7 --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  std::ifstream in(dir / "results.json");
  ASSERT_TRUE(in.good());
  const json j = json::parse(in);
  EXPECT_EQ(j["backend"], "offline");
  ASSERT_EQ(j["tasks"].size(), 2u);
  for (const char* t : {"stack", "pyramid"}) {
    EXPECT_EQ(j["tasks"][t]["runs"], 2) << t;
    EXPECT_GE(j["tasks"][t]["success_rate"].get<double>(), 50.0) << t;
  }
  EXPECT_EQ(j["episodes"].size(), 4u);
  EXPECT_FALSE(j["commit"].get<std::string>().empty());
  EXPECT_GT(j["thresholds"].size(), 5u);
  std::ifstream md(dir / "results.md");
  std::stringstream text;
  text << md.rdbuf();
  EXPECT_THAT(text.str(), HasSubstr("NARRATE (paper)"));
  EXPECT_THAT(text.str(), HasSubstr("| stack | 2 |"));
  const CliRun bad = testing::run_narrate("bench --tasks stack,cooking --runs 1");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("cooking"));
}

}  // namespace
}  // namespace narrate
