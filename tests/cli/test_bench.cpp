// narrate bench beyond one machine: --shard I/N runs one slice of the episode list, and
// `narrate bench merge` gives the results the unsharded run gives — or refuses, naming the
// files, shards that are not the N slices of one benchmark.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/run_cli.hpp"

namespace narrate {
namespace {

using nlohmann::json;
using testing::CliRun;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& what) {
  const fs::path d =
      fs::path(::testing::TempDir()) / ("narrate_bench_" + what + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

void write_json(const fs::path& p, const json& j) { std::ofstream(p) << j.dump(2); }

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `j` without the figures that measure wall time (how long, when, on how many cores): what
// must be the same however the episodes were spread over machines.
json without_wall_times(json j) {
  if (j.is_object()) {
    for (const char* k : {"wall_s", "date", "jobs", "shards", "real_time_factor"}) j.erase(k);
    for (auto& [k, v] : j.items()) v = without_wall_times(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = without_wall_times(v);
  }
  return j;
}

// results.md without its line about the run (commit, date, wall time, jobs).
std::string without_run_line(const std::string& md) {
  std::istringstream in(md);
  std::string out;
  for (std::string line; std::getline(in, line);)
    if (line.find(" min wall") == std::string::npos) out += line + "\n";
  return out;
}

TEST(BenchShards, ThreeShardsMergeIntoTheResultsOfTheUnshardedRun) {
  // Pyramid (one arm) and Cook Steak (two arms), two seeds each: 4 episodes in 3 shards.
  const fs::path dir = fresh_dir("merge");
  // One commit for every run, even if the checkout changes while they go (NARRATE_COMMIT wins
  // over git describe).
  ::setenv("NARRATE_COMMIT", "test-bench-commit", 1);
  const std::string bench = "bench --tasks pyramid,steak --runs 2 --jobs 2";
  CliRun r = testing::run_narrate(bench + " --out " + (dir / "whole").string());
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  for (int i = 1; i <= 3; ++i) {
    r = testing::run_narrate(bench + " --shard " + std::to_string(i) + "/3 --out " +
                             (dir / "shards").string());
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_THAT(r.out, HasSubstr("shard " + std::to_string(i) + "/3"));
  }
  // The documented split: episode i (task-major, from 0) is in shard i mod 3 + 1.
  const json second = read_json(dir / "shards" / "shard-2-of-3.json");
  ASSERT_EQ(second["episodes"].size(), 1u);
  EXPECT_EQ(second["episodes"][0]["task"], "pyramid");
  EXPECT_EQ(second["episodes"][0]["seed"], 2);
  EXPECT_EQ(second["shard"], (json{{"index", 2}, {"count", 3}}));
  EXPECT_EQ(second["options"]["runs"], 2);
  EXPECT_EQ(second["commit"], "test-bench-commit");

  r = testing::run_narrate("bench merge " + (dir / "shards").string() + " --out " +
                           (dir / "merged").string());
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("merged 3 shards (4 episodes)"));
  const json whole = read_json(dir / "whole" / "results.json");
  const json merged = read_json(dir / "merged" / "results.json");
  EXPECT_EQ(without_wall_times(merged), without_wall_times(whole));
  ASSERT_EQ(merged["shards"].size(), 3u);
  EXPECT_EQ(without_run_line(read_text(dir / "merged" / "results.md")),
            without_run_line(read_text(dir / "whole" / "results.md")));

  // The end-effector distance per arm, and summed as Table II has it.
  for (const json& e : whole["episodes"]) {
    ASSERT_TRUE(e.contains("ee_distance_per_arm_m")) << e.dump();
    const json& arms = e["ee_distance_per_arm_m"];
    EXPECT_EQ(arms.size(), e["task"] == "steak" ? 2u : 1u) << e.dump();
    double sum = 0.0;
    for (const auto& [arm, d] : arms.items()) sum += d.get<double>();
    EXPECT_NEAR(sum, e["ee_distance_m"].get<double>(), 1e-9);
  }
  const json& steak = whole["tasks"]["steak"];
  ASSERT_GT(steak["success_rate"].get<double>(), 0.0) << steak.dump();
  EXPECT_GT(steak["ee_distance_per_arm_m"]["left"]["mean"].get<double>(), 0.1);
  EXPECT_GT(steak["ee_distance_per_arm_m"]["right"]["mean"].get<double>(), 0.1);
  const std::string md = read_text(dir / "whole" / "results.md");
  EXPECT_THAT(md, HasSubstr("| distance m | distance per arm m |"));
  EXPECT_THAT(md, ::testing::ContainsRegex("\\| steak \\|.*\\| left [0-9.]+±[0-9.]+, right "));
  fs::remove_all(dir);
}

// `narrate bench merge ARGS --out DIR`.
CliRun merge(const std::string& args, const fs::path& out) {
  return testing::run_narrate("bench merge " + args + " --out " + out.string());
}

// A merge refused as bad input (exit 2), with `text` in its message.
MATCHER_P(RefusedWith, text, "") {
  *result_listener << "exit " << arg.code << ", stderr: " << arg.err;
  return arg.code == 2 && arg.err.find(text) != std::string::npos;
}

// A copy of the shards of `good` in `dir`, with `edit` applied to shard `index`'s JSON (0: to
// every shard's).
fs::path variant(const fs::path& good, const fs::path& dir, int index,
                 const std::function<void(json&)>& edit) {
  fs::create_directories(dir);
  for (int i = 1; i <= 3; ++i) {
    const std::string file = "shard-" + std::to_string(i) + "-of-3.json";
    json j = read_json(good / file);
    if (index == 0 || i == index) edit(j);
    write_json(dir / file, j);
  }
  return dir;
}

TEST(BenchShards, MergeRefusesShardsThatAreNotTheSlicesOfOneBenchmark) {
  // Three shards of a tiny benchmark, its episodes cut short after 0.2 s of sim time.
  const fs::path dir = fresh_dir("refuse"), good = dir / "good", out = dir / "out";
  ::setenv("NARRATE_COMMIT", "test-bench-commit", 1);
  for (int i = 1; i <= 3; ++i) {
    const CliRun r = testing::run_narrate(
        "bench --tasks stack,l,pyramid --runs 1 --time-limit "
        "0.2 --shard " +
        std::to_string(i) + "/3 --out " + good.string());
    ASSERT_EQ(r.code, 0) << r.out << r.err;
  }
  {
    SCOPED_TRACE("the good shards merge, in the order of the episode list");
    const CliRun r = merge(good.string(), out);
    ASSERT_EQ(r.code, 0) << r.err;
    const json j = read_json(out / "results.json");
    ASSERT_EQ(j["episodes"].size(), 3u);
    EXPECT_EQ(j["episodes"][1]["task"], "l");
    EXPECT_EQ(j["options"]["time_limit_s"], 0.2);
    EXPECT_EQ(j["tasks"]["stack"]["failed_seeds"], (json{1}));  // cut short: not done
  }
  const auto noop = [](json&) {};
  const fs::path missing = variant(good, dir / "missing", 0, noop);
  fs::remove(missing / "shard-2-of-3.json");
  EXPECT_THAT(merge(missing.string(), out), RefusedWith("missing shard 2/3 (have 2 of 3)"));

  const fs::path twice = dir / "twice";
  fs::create_directories(twice);
  fs::copy_file(good / "shard-1-of-3.json", twice / "shard-1-of-3.json");
  EXPECT_THAT(merge(good.string() + " " + twice.string(), out),
              RefusedWith("shard 1/3 twice: " + (good / "shard-1-of-3.json").string() + " and " +
                          (twice / "shard-1-of-3.json").string()));

  const fs::path runs = variant(good, dir / "runs", 2, [](json& j) { j["options"]["runs"] = 2; });
  EXPECT_THAT(merge(runs.string(), out),
              RefusedWith("different options (runs: 1 in " + (runs / "shard-1-of-3.json").string() +
                          ", 2 in " + (runs / "shard-2-of-3.json").string()));
  const fs::path ablation =
      variant(good, dir / "ablation", 3, [](json& j) { j["options"]["objective_only"] = true; });
  EXPECT_THAT(merge(ablation.string(), out), RefusedWith("different options (objective_only: "));
  const fs::path commit =
      variant(good, dir / "commit", 3, [](json& j) { j["commit"] = "0123456789ab"; });
  EXPECT_THAT(merge(commit.string(), out), RefusedWith("different commits"));
  EXPECT_THAT(merge(commit.string(), out), RefusedWith("\"0123456789ab\" in "));

  const fs::path task =
      variant(good, dir / "task", 0, [](json& j) { j["options"]["tasks"][0] = "juggle"; });
  EXPECT_THAT(merge(task.string(), out), RefusedWith("\"juggle\" is not the name of a task"));
  const fs::path count = variant(good, dir / "count", 3, [](json& j) { j["shard"]["count"] = 4; });
  EXPECT_THAT(merge(count.string(), out), RefusedWith("is shard 3/4 but"));
  const fs::path moved =
      variant(good, dir / "episodes", 1, [](json& j) { j["episodes"][0]["seed"] = 7; });
  EXPECT_THAT(merge(moved.string(), out), RefusedWith("its episodes are not those of shard 1/3"));

  const fs::path other = dir / "other";
  fs::create_directories(other);
  write_json(other / "shard-1-of-1.json", json{{"tasks", json::array()}});
  EXPECT_THAT(merge(other.string(), out), RefusedWith("not the partial results of a shard"));
  std::ofstream(other / "shard-1-of-1.json") << "{ not json";
  EXPECT_THAT(merge(other.string(), out), RefusedWith("not JSON"));
  const fs::path empty = dir / "empty";
  fs::create_directories(empty);
  EXPECT_THAT(merge(empty.string(), out), RefusedWith("no shard-I-of-N.json"));
  EXPECT_THAT(merge((dir / "nonexistent").string(), out), RefusedWith("no such file or directory"));
  fs::remove_all(dir);
}

TEST(BenchShards, BadShardFlagsAreExitTwoNamingTheFlag) {
  for (const char* bad : {"0/3", "4/3", "3", "a/b", "1/0", "-1/2"}) {
    const CliRun r = testing::run_narrate(std::string("bench --runs 1 --shard ") + bad);
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_THAT(r.err, HasSubstr("--shard")) << bad;
  }
  const CliRun twice = testing::run_narrate("bench --runs 1 --tasks stack,l,stack");
  EXPECT_EQ(twice.code, 2);
  EXPECT_THAT(twice.err, HasSubstr("--tasks names stack twice"));
  const CliRun merge = testing::run_narrate("bench merge");
  EXPECT_EQ(merge.code, 2);
  EXPECT_THAT(merge.err, HasSubstr("missing SHARDS"));
}

TEST(BenchPerception, PerceptionRunsShowTheirFiguresBesideAGroundTruthRun) {
  const fs::path truth = fresh_dir("truth"), seen = fresh_dir("seen");
  const std::string common = "bench --tasks stack --runs 1 --seed 2 --time-limit 2 --jobs 1 ";
  const CliRun t = testing::run_narrate(common + "--out " + truth.string());
  ASSERT_EQ(t.code, 0) << t.err;
  const CliRun p = testing::run_narrate(common + "--perception --beside " + truth.string() +
                                        " --out " + seen.string());
  ASSERT_EQ(p.code, 0) << p.err << p.out;
  const json r = read_json(seen / "results.json");
  EXPECT_TRUE(r["options"]["perception"]);
  ASSERT_TRUE(r["tasks"]["stack"].contains("perception")) << r["tasks"].dump();
  EXPECT_GE(r["tasks"]["stack"]["perception"]["frames"].get<long>(), 2 * 20);
  EXPECT_TRUE(r["episodes"][0].contains("perception"));
  EXPECT_FALSE(r["beside"]["perception"]);
  EXPECT_TRUE(r["beside"]["tasks"].contains("stack"));
  const std::string md = read_text(seen / "results.md");
  EXPECT_THAT(md, HasSubstr("## Perception in the loop"));
  EXPECT_THAT(md, HasSubstr("paper real world SR %"));
  EXPECT_THAT(md, HasSubstr("beside SR %"));
  EXPECT_THAT(md, HasSubstr("perception in the loop)"));  // the method's name in Tables I, II
  // A ground-truth run's results.md has no perception table.
  EXPECT_THAT(read_text(truth / "results.md"), ::testing::Not(HasSubstr("## Perception")));
}

TEST(BenchPerception, ABesideDirectoryWithoutResultsIsExitTwoNamingIt) {
  const fs::path empty = fresh_dir("empty");
  const CliRun r = testing::run_narrate("bench --tasks stack --runs 1 --perception --beside " +
                                        empty.string() + " --out " + fresh_dir("x").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr((empty / "results.json").string()));
}

}  // namespace
}  // namespace narrate
