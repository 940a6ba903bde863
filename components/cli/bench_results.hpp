#pragma once
// narrate bench's data: the episode list and its shards, the row each episode leaves, the
// partial results a shard writes, their merge, and results.json / results.md — written from
// the rows alone, so a merged run and an unsharded one give the same files.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace narrate::cli::bench {

/// What a benchmark runs. Equal options give the same episodes, and on one commit the same
/// verdicts: shards of one benchmark must agree on every field.
struct Options {
  std::vector<std::string> tasks;  ///< canonical task names, in the order given
  int runs = 50;                   ///< episodes per task
  int first_seed = 1;              ///< seeds first_seed .. first_seed + runs - 1
  std::string backend = "offline", model, base_url;
  bool objective_only = false;
  double time_limit_s = 0.0;    ///< sim seconds per episode; 0: each task's own limit
  bool perception = false;      ///< perception in the loop: the plan is made on the estimate
  std::string robot = "panda";  ///< the arm model

  nlohmann::json to_json() const;
  /// Throws InputError naming `where` for a missing or mistyped field.
  static Options from_json(const nlohmann::json& j, const std::string& where);
  /// The `narrate run` flags every episode gets, after --task and --seed.
  std::vector<std::string> run_flags() const;
};

/// The rates of another benchmark's results (DIR/results.json) to show beside these: its
/// options, commit and per task SR / Co / Pl / Cd. Throws InputError naming the file.
nlohmann::json beside_json(const std::string& dir);

/// One episode of the list.
struct Episode {
  std::string task;
  unsigned seed = 0;
};

/// Every episode of `o`, task-major: each task of o.tasks in order, its seeds ascending.
std::vector<Episode> episode_list(const Options& o);

/// Slice I of N of the episode list: episode number i (0-based, in episode_list() order) is in
/// slice i mod N + 1. Round robin, so every slice gets its share of each task (tasks differ in
/// length); depends on nothing but the options, so every machine computes the same split.
struct Shard {
  int index = 1;  ///< 1 .. count
  int count = 1;
  /// "I/N"; throws UsageError unless 1 <= I <= N.
  static Shard parse(const std::string& text);
  std::string name() const;       ///< "2/3"
  std::string file_name() const;  ///< "shard-2-of-3.json"
  std::vector<Episode> of(const std::vector<Episode>& all) const;
};

/// The row results.json keeps of one episode: task, seed, wall_s and the verdict's figures —
/// or "error" when `verdict` is not one (`failure` says how the run ended).
nlohmann::json episode_row(const Episode& e, const std::optional<std::string>& verdict,
                           const std::string& failure, double wall_s);

/// Where and how episodes ran: what results.json records beside the figures.
struct RunFacts {
  std::string commit, date;
  double wall_s = 0.0;
  int jobs = 0;
  nlohmann::json shards = nullptr;  ///< a merge: each shard's {shard, date, wall_s, jobs, host}
};

/// The commit the episodes run: NARRATE_COMMIT when set (a container built without .git), else
/// `git describe` of the source tree, else "unknown". The date now (UTC). The host's name.
std::string source_commit();
std::string utc_now();
std::string host_name();

/// The partial results of one shard: {"narrate_bench_shard": 1, "shard", "options", "commit",
/// "date", "wall_s", "jobs", "host", "thresholds", "progression", "episodes"}.
nlohmann::json shard_json(const Options& o, const Shard& s, const RunFacts& facts,
                          const nlohmann::json& rows);

/// results.json of a whole benchmark: options, facts, thresholds, per-task figures (SR,
/// Co/Pl/Cd, time and end-effector distance, summed and per arm) and every episode's row.
nlohmann::json results_json(const Options& o, const RunFacts& facts, const nlohmann::json& rows);

/// The shards' partial results combined into results_json(). Throws InputError when they are
/// not the N slices of one benchmark: different options, commits or N, a slice missing or
/// twice, or a slice whose episodes are not its own. `paths[i]` names `shards[i]`.
nlohmann::json merge_shards(const std::vector<nlohmann::json>& shards,
                            const std::vector<std::string>& paths);

/// results.md (Tables I and II in the paper's layout, the paper's rows first; per-task figures;
/// per-arm distances; thresholds) from results.json alone.
std::string results_md(const nlohmann::json& results);

/// One line per task for the terminal ("stack: SR 100 %, Co/Pl/Cd 0/0/0 %, ...").
std::string summary_lines(const nlohmann::json& results);

}  // namespace narrate::cli::bench
