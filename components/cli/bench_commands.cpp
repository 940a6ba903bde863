// narrate bench: the paper's Tables I and II measured here. Every episode is a `narrate run`
// child process (isolated: a crash or a hang costs one episode, not the benchmark), run --jobs
// at a time by the launch Supervisor; the results go to DIR/results.json and DIR/results.md.
// `--shard I/N` runs one slice of the episodes into DIR/shard-I-of-N.json, and `narrate bench
// merge` combines the N slices into the same results.json and results.md.

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "bench_results.hpp"
#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/launch/launch.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::vector<std::string> parse_tasks(const std::string& list) {
  std::vector<std::string> tasks;
  std::stringstream ss(list);
  for (std::string t; std::getline(ss, t, ',');) {
    if (t.empty()) continue;
    const std::string name = sim::task_name(sim::parse_task(t));  // names the valid ones
    if (std::find(tasks.begin(), tasks.end(), name) != tasks.end())
      throw UsageError{"--tasks names " + name + " twice"};
    tasks.push_back(name);
  }
  if (tasks.empty()) throw UsageError{"--tasks is empty"};
  return tasks;
}

// "[3/12] stack seed 3: success 15.6 s Co  (1.6 s wall)"
std::string progress(std::size_t done, std::size_t total, const json& row) {
  char wall[32];
  std::snprintf(wall, sizeof wall, "  (%.1f s wall)", row["wall_s"].get<double>());
  std::ostringstream s;
  s << "[" << done << "/" << total << "] " << row["task"].get<std::string>() << " seed "
    << row["seed"].get<unsigned>() << ": ";
  if (row.contains("error")) {
    s << "ERROR " << row["error"].get<std::string>();
  } else {
    char t[32];
    std::snprintf(t, sizeof t, " %.1f s", row.value("time_s", 0.0));
    s << (row["success"].get<bool>() ? "success" : "failed") << t
      << (row.value("collision", false) ? " Co" : "")
      << (row.value("code_failure", false) ? " Cd" : "");
  }
  return s.str() + wall;
}

std::string minutes(double seconds) {
  char m[32];
  std::snprintf(m, sizeof m, "%.1f", seconds / 60.0);
  return m;
}

// Writes `text` to `path` through a temporary file and a rename, so a reader of a shared
// volume never sees half a file.
void write_file(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.parent_path() / ("." + path.filename().string() + ".tmp");
  {
    std::ofstream out(tmp);
    out << text;
    if (!out.flush()) throw InputError(tmp.string() + ": cannot write");
  }
  fs::rename(tmp, path);
}

// What the episodes left, in the order they were given, and what ended the batch.
struct Ran {
  json rows = json::array();
  launch::LaunchOutcome outcome;
  double wall_s = 0.0;
};

// Runs each episode as a `narrate run` child, `jobs` at a time; Ctrl-C stops them all.
Ran run_episodes(const bench::Options& o, const std::vector<bench::Episode>& episodes, int jobs) {
  static const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::vector<launch::ProcessSpec> specs;
  std::map<std::string, std::size_t> index;
  for (const bench::Episode& e : episodes) {
    launch::ProcessSpec p;
    p.name = e.task + " seed " + std::to_string(e.seed);
    p.argv = {self, "run", "--task", e.task, "--seed", std::to_string(e.seed)};
    for (const std::string& f : o.run_flags()) p.argv.push_back(f);
    index[p.name] = specs.size();
    specs.push_back(std::move(p));
  }
  Ran ran;
  std::vector<json> rows(episodes.size());
  std::size_t done = 0;
  launch::SupervisorOptions so;
  so.json = true;  // each run's last line is its verdict
  so.tag = "bench";
  so.max_running = jobs;
  so.on_exit = [&](const launch::ProcessExit& x) {
    const std::size_t i = index.at(x.name);
    rows[i] = bench::episode_row(episodes[i], x.verdict, x.describe(), x.wall_s);
    std::cout << progress(++done, episodes.size(), rows[i]) << "\n" << std::flush;
  };
  const auto wall0 = std::chrono::steady_clock::now();
  launch::Supervisor supervisor(std::move(specs), so);
  {
    const launch::StopOnSignals signals(supervisor);
    ran.outcome = supervisor.run();
  }
  ran.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  for (json& r : rows) ran.rows.push_back(std::move(r));
  return ran;
}

int run_bench(const std::vector<std::string>& args) {
  std::string tasks_arg = "stack,pyramid,l,clean,wet,steak", out_dir = "bench-results", shard_arg,
              beside_dir;
  bench::Options o;
  int jobs = 2;
  ArgParser p(
      "bench",
      "Runs N episodes per task (seeds S .. S+N-1) from the paper's queries and reports\n"
      "the paper's Tables I and II: success rate, Co/Pl/Cd failure rates, mean and std of\n"
      "time and end-effector distance (summed over the arms, and per arm) of the successful\n"
      "runs, with the paper's rows beside, in DIR/results.json and DIR/results.md.\n"
      "Each episode is a `narrate run` process; --jobs of them run at once.\n\n"
      "Many machines: the episode list (each task of --tasks in order, its seeds ascending)\n"
      "is split round robin into N shards (episode i, from 0, is in shard i mod N + 1).\n"
      "`--shard I/N` runs shard I and writes DIR/shard-I-of-N.json (the slice, its episodes,\n"
      "the commit and the options); `narrate bench merge DIR...` combines the N shards into\n"
      "the results.json and results.md the unsharded run writes. The commit recorded is\n"
      "`git describe` of the source tree, or $NARRATE_COMMIT when set (a container image\n"
      "built without .git: docker build --build-arg NARRATE_COMMIT=...).");
  p.option("--tasks", "LIST", "comma-separated (default stack,pyramid,l,clean,wet,steak)",
           &tasks_arg);
  p.option("--robot", "NAME",
           "the arm model of every arm (default panda; narrate sim robots lists them)", &o.robot);
  p.option("--runs", "N", "episodes per task (default 50)", &o.runs);
  p.option("--seed", "S", "first seed (default 1)", &o.first_seed);
  p.option("--llm", "BACKEND", "offline (default) or openai (replay needs one cassette per run)",
           &o.backend);
  p.option("--model", "NAME", "openai: the model", &o.model);
  p.option("--base-url", "URL", "openai: the server", &o.base_url);
  p.flag("--objective-only", "drop the OD constraints (the NARRATE† ablation)", &o.objective_only);
  p.option("--time-limit", "S", "sim seconds per episode (default: each task's limit)",
           &o.time_limit_s);
  p.flag("--perception",
         "perception in the loop: every episode plans on the cameras' estimate (narrate run "
         "--perception); results.md adds a perception table with the paper's real-world row",
         &o.perception);
  p.option("--beside", "DIR",
           "a benchmark of the same tasks whose rates results.md shows beside these (e.g. the "
           "ground-truth run beside a --perception one): DIR/results.json",
           &beside_dir);
  p.option("--jobs", "J", "episodes at once (default 2: this machine's cores)", &jobs);
  p.option("--shard", "I/N", "run only shard I of N (1 <= I <= N) and write DIR/shard-I-of-N.json",
           &shard_arg);
  p.option("--out", "DIR", "where the results go (default bench-results)", &out_dir);
  if (!p.parse(args)) return kExitOk;
  if (o.runs < 1) throw UsageError{"--runs must be >= 1"};
  if (o.first_seed < 0) throw UsageError{"--seed must be >= 0"};
  if (jobs < 1 || jobs > 64) throw UsageError{"--jobs must be 1 .. 64"};
  if (o.time_limit_s < 0.0) throw UsageError{"--time-limit must be >= 0"};
  if (o.backend == "replay")
    throw UsageError{"--llm replay replays one episode: use narrate run --cassette"};
  if (o.backend != "offline" && o.backend != "openai")
    throw UsageError{"--llm must be offline or openai"};
  o.tasks = parse_tasks(tasks_arg);
  const std::optional<bench::Shard> shard =
      p.given("--shard") ? std::optional(bench::Shard::parse(shard_arg)) : std::nullopt;
  // Read before the episodes run: a bad --beside costs nothing.
  const json beside = beside_dir.empty() ? json(nullptr) : bench::beside_json(beside_dir);
  fs::create_directories(out_dir);

  const std::vector<bench::Episode> all = bench::episode_list(o);
  const std::vector<bench::Episode> mine = shard ? shard->of(all) : all;
  std::cout << "narrate bench: " << o.tasks.size() << " tasks x " << o.runs << " runs, backend "
            << o.backend << (o.objective_only ? " (objective only)" : "") << ", " << jobs
            << " at a time";
  if (shard)
    std::cout << "; shard " << shard->name() << ": " << mine.size() << " of " << all.size();
  std::cout << "\n" << std::flush;
  bench::RunFacts facts;
  facts.commit = bench::source_commit();  // what the episodes run, not what HEAD is at the end
  facts.date = bench::utc_now();
  facts.jobs = jobs;
  const Ran ran = run_episodes(o, mine, jobs);
  facts.wall_s = ran.wall_s;
  if (ran.outcome.cause != launch::LaunchOutcome::Cause::BatchDone) {
    std::cerr << "narrate bench: " << ran.outcome.message << "; nothing written\n";
    return ran.outcome.exit_code;
  }

  if (shard) {
    const fs::path path = fs::path(out_dir) / shard->file_name();
    write_file(path, bench::shard_json(o, *shard, facts, ran.rows).dump(2) + "\n");
    std::cout << "\nwall " << minutes(facts.wall_s) << " min; wrote " << path.string() << " (shard "
              << shard->name() << ", " << mine.size()
              << " episodes); combine the shards with: narrate bench merge " << out_dir << "\n";
    return kExitOk;
  }
  json results = bench::results_json(o, facts, ran.rows);
  if (!beside.is_null()) results["beside"] = beside;
  write_file(fs::path(out_dir) / "results.json", results.dump(2) + "\n");
  write_file(fs::path(out_dir) / "results.md", bench::results_md(results));
  std::cout << "\n"
            << bench::summary_lines(results) << "wall " << minutes(facts.wall_s) << " min; wrote "
            << out_dir << "/results.json and " << out_dir << "/results.md\n";
  return kExitOk;
}

// The shard files of `where`: a shard-I-of-N.json itself, or every one in a directory.
std::vector<fs::path> shard_files(const std::string& where) {
  const fs::path p(where);
  if (fs::is_regular_file(p)) return {p};
  if (!fs::is_directory(p)) throw InputError(where + ": no such file or directory");
  std::vector<fs::path> found;
  for (const auto& entry : fs::directory_iterator(p)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.rfind("shard-", 0) == 0 &&
        name.find("-of-") != std::string::npos && entry.path().extension() == ".json")
      found.push_back(entry.path());
  }
  if (found.empty())
    throw InputError(where + ": no shard-I-of-N.json (written by narrate bench --shard I/N --out " +
                     where + ")");
  std::sort(found.begin(), found.end());
  return found;
}

int merge(const std::vector<std::string>& args) {
  std::vector<std::string> dirs;
  std::string out_dir = "bench-results";
  ArgParser p("bench merge",
              "Combines the partial results of the N shards of one benchmark (narrate bench\n"
              "--shard I/N, on one machine or many) into DIR/results.json and DIR/results.md,\n"
              "the same files the unsharded run writes. Each SHARDS is a directory holding\n"
              "shard-I-of-N.json files, or one such file. Refused, naming the files: shards of\n"
              "different options, commits or N, a shard missing or given twice.");
  p.positionals("SHARDS", "a directory of shard-I-of-N.json files, or one such file", &dirs);
  p.option("--out", "DIR", "where results.json and results.md go (default bench-results)",
           &out_dir);
  if (!p.parse(args)) return kExitOk;
  std::vector<json> shards;
  std::vector<std::string> paths;
  for (const std::string& d : dirs)
    for (const fs::path& f : shard_files(d)) {
      std::ifstream in(f);
      json j = json::parse(in, nullptr, false);
      if (j.is_discarded()) throw InputError(f.string() + ": not JSON");
      shards.push_back(std::move(j));
      paths.push_back(f.string());
    }
  const json results = bench::merge_shards(shards, paths);
  if (results["commit"] == "unknown")
    std::cerr << "narrate bench merge: warning: the shards' commit is unknown (no git checkout, "
                 "no NARRATE_COMMIT): nothing shows that they ran the same code\n";
  fs::create_directories(out_dir);
  write_file(fs::path(out_dir) / "results.json", results.dump(2) + "\n");
  write_file(fs::path(out_dir) / "results.md", bench::results_md(results));
  std::cout << "merged " << shards.size() << " shards (" << results["episodes"].size()
            << " episodes)\n"
            << bench::summary_lines(results) << "wrote " << out_dir << "/results.json and "
            << out_dir << "/results.md\n";
  return kExitOk;
}

}  // namespace

void register_bench_commands(Registry& registry) {
  registry.add(
      {{"bench"}, "the paper's benchmark: N episodes per task, Tables I and II", run_bench});
  registry.add({{"bench", "merge"}, "combine the shards of a benchmark into its results", merge});
}

}  // namespace narrate::cli
