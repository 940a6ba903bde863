// narrate bench's episode list, shards, rows, merge and results files (see bench_results.hpp).

#include "bench_results.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/core/statistics.hpp"
#include "narrate/episode/executive.hpp"
#include "narrate/sim/checkers.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::cli::bench {
namespace {

using nlohmann::json;

// The paper's rows (Table I: SR and Co/Pl/Cd in %; Table II: time s and distance m, mean and
// std; cubes and clean are averaged there).
struct PaperRow {
  const char* method;
  int sr[6], co[6], pl[6], cd[6];
};
const char* kPaperTasks[6] = {"stack", "l", "pyramid", "clean", "wet", "steak"};
const PaperRow kPaperTable1[] = {
    {"CaP",
     {98, 10, 16, 22, 4, 0},
     {0, 60, 2, 10, 36, 20},
     {2, 16, 76, 48, 40, 48},
     {0, 14, 6, 20, 20, 32}},
    {"VoxPoser",
     {26, 0, 16, 48, 6, 0},
     {48, 76, 38, 6, 10, 0},
     {0, 0, 22, 22, 24, 74},
     {26, 24, 24, 24, 60, 26}},
    {"NARRATE†",
     {50, 24, 32, 64, 64, 0},
     {48, 66, 58, 10, 18, 50},
     {2, 10, 10, 26, 18, 50},
     {0, 0, 0, 0, 0, 0}},
    {"NARRATE",
     {92, 58, 76, 62, 68, 30},
     {2, 12, 2, 4, 16, 30},
     {6, 30, 22, 34, 16, 40},
     {0, 0, 0, 0, 0, 0}},
};
struct PaperEfficiency {
  const char* method;
  const char* cols[6];  // cubes+clean time, dist, wet time, dist, steak time, dist
};
const PaperEfficiency kPaperTable2[] = {
    {"CaP", {"35±3", "2.2±0.1", "188±24", "2.6±0.5", "–", "–"}},
    {"VoxPoser", {"409±89", "2.1±0.2", "203±17", "1.6±0.1", "–", "–"}},
    {"NARRATE†", {"38±6", "2.5±0.2", "91±11", "1.3±0.2", "–", "–"}},
    {"NARRATE", {"23±2", "1.7±0.2", "65±7", "1.2±0.1", "91±13", "2.0±0.2"}},
};

// The verdict fields an episode's row keeps.
const char* kRowFields[] = {
    "success",          "collision",     "planning_failure",      "code_failure",
    "time_s",           "ee_distance_m", "ee_distance_per_arm_m", "reasons",
    "real_time_factor", "perception"};

constexpr int kShardFormat = 1;

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double stdev(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

double pct(int k, int n) { return n > 0 ? 100.0 * k / n : 0.0; }

std::string fmt(const char* f, double a, double b = 0.0) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

// One task's figures over its rows.
struct Stats {
  int runs = 0, success = 0, co = 0, pl = 0, cd = 0, errors = 0;
  std::vector<double> time, dist;
  std::map<std::string, std::vector<double>> arm_dist;  // per arm, successful runs
  std::vector<unsigned> failed;
  // Perception in the loop, every run with figures: per-run medians and maxima, frames.
  std::vector<double> latency_median, error_median, error_max, rtf;
  long frames = 0, stale_waits = 0;
};

Stats stats_of(const json& rows, const std::string& task) {
  Stats s;
  for (const json& row : rows) {
    if (row.at("task") != task) continue;
    ++s.runs;
    const unsigned seed = row.at("seed").get<unsigned>();
    if (row.contains("error")) {  // no verdict: counted as a planning failure
      ++s.errors;
      ++s.pl;
      s.failed.push_back(seed);
      continue;
    }
    if (row.contains("perception") && row["perception"].is_object()) {
      const json& p = row["perception"];
      s.latency_median.push_back(p.value("latency_ms_median", 0.0));
      if (p.value("position_error_samples", 0L) > 0) {
        s.error_median.push_back(p.value("position_error_mm_median", 0.0));
        s.error_max.push_back(p.value("position_error_mm_max", 0.0));
      }
      s.frames += p.value("frames", 0L);
      s.stale_waits += p.value("stale_waits", 0L);
      s.rtf.push_back(row.value("real_time_factor", 0.0));
    }
    const bool ok = row.at("success").get<bool>();
    const bool cd = row.value("code_failure", false);
    s.success += ok;
    s.co += row.value("collision", false);
    s.cd += cd;
    s.pl += !ok && !cd;
    if (!ok) {
      s.failed.push_back(seed);
      continue;
    }
    s.time.push_back(row.at("time_s").get<double>());
    s.dist.push_back(row.at("ee_distance_m").get<double>());
    if (row.contains("ee_distance_per_arm_m"))
      for (const auto& [arm, d] : row["ee_distance_per_arm_m"].items())
        s.arm_dist[arm].push_back(d.get<double>());
  }
  return s;
}

double median(const std::vector<double>& v) { return percentile(v, 0.5); }

double largest(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

json task_json(const Stats& s) {
  json arms = json::object();
  for (const auto& [arm, d] : s.arm_dist) arms[arm] = {{"mean", mean(d)}, {"std", stdev(d)}};
  json t = {{"runs", s.runs},
            {"success_rate", pct(s.success, s.runs)},
            {"co", pct(s.co, s.runs)},
            {"pl", pct(s.pl, s.runs)},
            {"cd", pct(s.cd, s.runs)},
            {"errors", s.errors},
            {"time_s_mean", mean(s.time)},
            {"time_s_std", stdev(s.time)},
            {"ee_distance_m_mean", mean(s.dist)},
            {"ee_distance_m_std", stdev(s.dist)},
            {"ee_distance_per_arm_m", arms},
            {"failed_seeds", s.failed}};
  if (!s.latency_median.empty())
    t["perception"] = {{"frames", s.frames},
                       {"latency_ms_median", median(s.latency_median)},
                       {"position_error_mm_median", median(s.error_median)},
                       {"position_error_mm_max", largest(s.error_max)},
                       {"stale_waits", s.stale_waits},
                       {"real_time_factor_median", median(s.rtf)}};
  return t;
}

// What judged the episodes: progression and judge thresholds of the build that ran them.
json judging_of_this_build() {
  const episode::Progression prog;
  json th = json::object();
  for (const auto& [name, value] : sim::Thresholds{}.entries()) th[name] = value;
  return {{"progression",
           {{"eps1", prog.objective_epsilon},
            {"eps2", prog.delta_epsilon},
            {"eps2_steps", prog.delta_steps},
            {"t_max_s", prog.max_time}}},
          {"thresholds", th},
          {"thresholds_text", sim::Thresholds{}.to_string()}};
}

// A required field of a JSON object, or InputError naming where.
const json& field(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw InputError(where + ": missing \"" + key + "\"");
  return j[key];
}

template <class T>
T get(const json& j, const char* key, const std::string& where) {
  try {
    return field(j, key, where).get<T>();
  } catch (const json::exception&) {
    throw InputError(where + ": \"" + key + "\" has the wrong type");
  }
}

// The first key in which two objects differ, as "runs: 3 in A, 5 in B".
std::string first_difference(const json& a, const json& b, const std::string& an,
                             const std::string& bn) {
  std::set<std::string> keys;
  for (const auto& [k, v] : a.items()) keys.insert(k);
  for (const auto& [k, v] : b.items()) keys.insert(k);
  for (const std::string& k : keys) {
    const json va = a.value(k, json(nullptr)), vb = b.value(k, json(nullptr));
    if (va != vb) return k + ": " + va.dump() + " in " + an + ", " + vb.dump() + " in " + bn;
  }
  return "";
}

std::string shard_name(const json& shard) {
  return std::to_string(shard.value("index", 0)) + "/" + std::to_string(shard.value("count", 0));
}

// The shards' checks, one by one, each naming the files.
struct MergeCheck {
  const std::vector<json>& shards;
  const std::vector<std::string>& paths;

  void same_kind() const {
    for (std::size_t i = 0; i < shards.size(); ++i) {
      if (!shards[i].is_object() || shards[i].value("narrate_bench_shard", 0) != kShardFormat)
        throw InputError(paths[i] +
                         ": not the partial results of a shard (written by narrate bench "
                         "--shard I/N)");
    }
  }
  void same_benchmark() const {
    for (const char* key : {"options", "commit", "judging"}) {
      for (std::size_t i = 1; i < shards.size(); ++i) {
        const json &a = field(shards[0], key, paths[0]), &b = field(shards[i], key, paths[i]);
        if (a == b) continue;
        const std::string what =
            a.is_object() ? first_difference(a, b, paths[0], paths[i])
                          : a.dump() + " in " + paths[0] + ", " + b.dump() + " in " + paths[i];
        const std::string k = key;
        throw InputError("the shards ran " +
                         std::string(k == "options"  ? "different options"
                                     : k == "commit" ? "different commits"
                                                     : "with different judge thresholds") +
                         " (" + what + "): merge only the shards of one benchmark");
      }
    }
  }
  // Each slice 1..N once, with the episodes that are its own.
  void every_slice_once(const Options& o) const {
    const int n = get<int>(field(shards[0], "shard", paths[0]), "count", paths[0]);
    std::map<int, std::size_t> seen;
    for (std::size_t i = 0; i < shards.size(); ++i) {
      const json& s = field(shards[i], "shard", paths[i]);
      const int index = get<int>(s, "index", paths[i]), count = get<int>(s, "count", paths[i]);
      if (count != n)
        throw InputError(paths[i] + " is shard " + shard_name(s) + " but " + paths[0] +
                         " is one of " + std::to_string(n) +
                         ": merge only the shards of one split");
      if (index < 1 || index > n) throw InputError(paths[i] + ": no shard " + shard_name(s));
      if (const auto it = seen.find(index); it != seen.end())
        throw InputError("shard " + shard_name(s) + " twice: " + paths[it->second] + " and " +
                         paths[i]);
      seen[index] = i;
      check_episodes(o, Shard{index, n}, i);
    }
    std::string missing;
    for (int k = 1; k <= n; ++k)
      if (!seen.count(k))
        missing += (missing.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(n);
    if (!missing.empty())
      throw InputError(
          "missing shard" + std::string(missing.find(',') == std::string::npos ? "" : "s") + " " +
          missing + " (have " + std::to_string(seen.size()) + " of " + std::to_string(n) + ")");
  }
  void check_episodes(const Options& o, const Shard& s, std::size_t i) const {
    const json& rows = field(shards[i], "episodes", paths[i]);
    const std::vector<Episode> want = s.of(episode_list(o));
    bool same = rows.is_array() && rows.size() == want.size();
    for (std::size_t k = 0; same && k < want.size(); ++k)
      same = rows[k].is_object() && rows[k].value("task", "") == want[k].task &&
             rows[k].value("seed", -1) == static_cast<long>(want[k].seed);
    if (!same)
      throw InputError(paths[i] + ": its episodes are not those of shard " + s.name() +
                       " of its options");
  }
};

}  // namespace

// ---- Options, episodes, shards -------------------------------------------------------------

json Options::to_json() const {
  return {{"tasks", tasks},
          {"runs", runs},
          {"first_seed", first_seed},
          {"backend", backend},
          {"model", model},
          {"base_url", base_url},
          {"objective_only", objective_only},
          {"time_limit_s", time_limit_s},
          {"perception", perception},
          {"robot", robot}};
}

Options Options::from_json(const json& j, const std::string& where) {
  Options o;
  o.tasks = get<std::vector<std::string>>(j, "tasks", where);
  o.runs = get<int>(j, "runs", where);
  o.first_seed = get<int>(j, "first_seed", where);
  o.backend = get<std::string>(j, "backend", where);
  o.model = get<std::string>(j, "model", where);
  o.base_url = get<std::string>(j, "base_url", where);
  o.objective_only = get<bool>(j, "objective_only", where);
  o.time_limit_s = get<double>(j, "time_limit_s", where);
  // Results written before perception was in the loop have no key: those ran on the truth.
  o.perception = j.contains("perception") ? get<bool>(j, "perception", where) : false;
  // Results written before a second arm model was shipped ran on the Panda.
  o.robot = j.contains("robot") ? get<std::string>(j, "robot", where) : "panda";
  for (const std::string& t : o.tasks) {
    try {
      if (sim::task_name(sim::parse_task(t)) == t) continue;
    } catch (const InputError&) {
    }
    throw InputError(where + ": \"" + t + "\" is not the name of a task");
  }
  if (o.tasks.empty() || o.runs < 1 || o.first_seed < 0 || o.time_limit_s < 0.0)
    throw InputError(where + ": no tasks, runs < 1, a negative seed or time limit");
  return o;
}

std::vector<std::string> Options::run_flags() const {
  std::vector<std::string> a = {"--json", "--quiet", "--llm", backend};
  if (!model.empty()) a.insert(a.end(), {"--model", model});
  if (!base_url.empty()) a.insert(a.end(), {"--base-url", base_url});
  if (objective_only) a.push_back("--objective-only");
  if (time_limit_s > 0.0) a.insert(a.end(), {"--time-limit", json_number(time_limit_s)});
  if (perception) a.push_back("--perception");
  if (robot != "panda") a.insert(a.end(), {"--robot", robot});
  return a;
}

std::vector<Episode> episode_list(const Options& o) {
  std::vector<Episode> out;
  for (const std::string& t : o.tasks)
    for (int k = 0; k < o.runs; ++k) out.push_back({t, static_cast<unsigned>(o.first_seed + k)});
  return out;
}

Shard Shard::parse(const std::string& text) {
  const auto slash = text.find('/');
  const auto number = [&](const std::string& s) {
    char* end = nullptr;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (s.empty() || *end != '\0' || v < 1 || v > 1000000)
      throw UsageError{"--shard: expected I/N with 1 <= I <= N (the first shard is 1/N), found \"" +
                       text + "\""};
    return static_cast<int>(v);
  };
  if (slash == std::string::npos) number("");
  Shard s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (s.index > s.count) number("");
  return s;
}

std::string Shard::name() const { return std::to_string(index) + "/" + std::to_string(count); }

std::string Shard::file_name() const {
  return "shard-" + std::to_string(index) + "-of-" + std::to_string(count) + ".json";
}

std::vector<Episode> Shard::of(const std::vector<Episode>& all) const {
  std::vector<Episode> out;
  for (std::size_t i = static_cast<std::size_t>(index - 1); i < all.size();
       i += static_cast<std::size_t>(count))
    out.push_back(all[i]);
  return out;
}

// ---- Rows and facts ------------------------------------------------------------------------

json episode_row(const Episode& e, const std::optional<std::string>& verdict,
                 const std::string& failure, double wall_s) {
  json row = {{"task", e.task}, {"seed", e.seed}, {"wall_s", wall_s}};
  const json v = verdict ? json::parse(*verdict, nullptr, false) : json(nullptr);
  if (!v.is_object() || !v.contains("success") || !v["success"].is_boolean()) {
    row["error"] = "the run " + failure + " without a verdict";
    return row;
  }
  for (const char* k : kRowFields)
    if (v.contains(k)) row[k] = v[k];
  return row;
}

std::string source_commit() {
  if (const char* given = std::getenv("NARRATE_COMMIT"); given && *given) return given;
  const std::string cmd = std::string("git -C '") + NARRATE_SOURCE_DIR +
                          "' describe --always --dirty --abbrev=12 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "unknown";
  char buf[128] = {0};
  const bool ok = fgets(buf, sizeof buf, p) != nullptr;
  pclose(p);
  std::string s = ok ? buf : "unknown";
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s.empty() ? "unknown" : s;
}

std::string utc_now() {
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  return date;
}

std::string host_name() {
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) != 0) return "unknown";
  return host;
}

// ---- Shards and their merge ----------------------------------------------------------------

json shard_json(const Options& o, const Shard& s, const RunFacts& facts, const json& rows) {
  return {{"narrate_bench_shard", kShardFormat},
          {"shard", {{"index", s.index}, {"count", s.count}}},
          {"options", o.to_json()},
          {"commit", facts.commit},
          {"date", facts.date},
          {"wall_s", facts.wall_s},
          {"jobs", facts.jobs},
          {"host", host_name()},
          {"judging", judging_of_this_build()},
          {"episodes", rows}};
}

json merge_shards(const std::vector<json>& shards, const std::vector<std::string>& paths) {
  if (shards.empty()) throw InputError("no shards to merge");
  const MergeCheck check{shards, paths};
  check.same_kind();
  check.same_benchmark();
  const Options o = Options::from_json(shards[0]["options"], paths[0] + ": options");
  check.every_slice_once(o);

  // The rows in the order of the episode list, as the unsharded run writes them.
  std::map<std::pair<std::string, unsigned>, json> by_episode;
  RunFacts facts;
  facts.commit = shards[0]["commit"].get<std::string>();
  facts.shards = json::array();
  std::vector<const json*> ordered;
  for (const json& s : shards) ordered.push_back(&s);
  std::sort(ordered.begin(), ordered.end(), [](const json* a, const json* b) {
    return (*a)["shard"]["index"].get<int>() < (*b)["shard"]["index"].get<int>();
  });
  for (const json* s : ordered) {
    for (const json& row : (*s)["episodes"])
      by_episode[{row["task"].get<std::string>(), row["seed"].get<unsigned>()}] = row;
    const std::string date = s->value("date", "");
    if (facts.date.empty() || date < facts.date) facts.date = date;  // the first to start
    facts.wall_s += s->value("wall_s", 0.0);
    facts.jobs += s->value("jobs", 0);
    facts.shards.push_back({{"shard", shard_name((*s)["shard"])},
                            {"date", date},
                            {"wall_s", s->value("wall_s", 0.0)},
                            {"jobs", s->value("jobs", 0)},
                            {"host", s->value("host", "")}});
  }
  json rows = json::array();
  for (const Episode& e : episode_list(o)) rows.push_back(by_episode.at({e.task, e.seed}));
  json results = results_json(o, facts, rows);
  for (const char* k : {"progression", "thresholds", "thresholds_text"})
    results[k] = shards[0]["judging"][k];  // what judged the episodes, not this build's
  return results;
}

// ---- results.json --------------------------------------------------------------------------

json beside_json(const std::string& dir) {
  const std::string path = dir + "/results.json";
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read (written by narrate bench --out " + dir + ")");
  const json r = json::parse(in, nullptr, false);
  if (!r.is_object() || !r.contains("tasks") || !r.contains("options"))
    throw InputError(path + ": not the results.json of narrate bench");
  json tasks = json::object();
  for (const auto& [name, t] : r["tasks"].items())
    tasks[name] = {{"success_rate", field(t, "success_rate", path)},
                   {"co", field(t, "co", path)},
                   {"pl", field(t, "pl", path)},
                   {"cd", field(t, "cd", path)},
                   {"runs", field(t, "runs", path)}};
  const Options o = Options::from_json(r["options"], path + ": options");
  return {{"from", path},
          {"commit", r.value("commit", std::string("?"))},
          {"perception", o.perception},
          {"tasks", tasks}};
}

json results_json(const Options& o, const RunFacts& facts, const json& rows) {
  json results = {{"options", o.to_json()},
                  // The keys results.json had before "options" (kept for what reads them).
                  {"backend", o.backend},
                  {"objective_only", o.objective_only},
                  {"runs_per_task", o.runs},
                  {"first_seed", o.first_seed},
                  {"commit", facts.commit},
                  {"date", facts.date},
                  {"wall_s", facts.wall_s},
                  {"jobs", facts.jobs}};
  if (!facts.shards.is_null()) results["shards"] = facts.shards;
  results.update(judging_of_this_build());
  json per_task = json::object();
  for (const std::string& t : o.tasks) per_task[t] = task_json(stats_of(rows, t));
  results["tasks"] = per_task;
  results["episodes"] = rows;
  return results;
}

// ---- results.md ----------------------------------------------------------------------------

namespace {

std::string mean_std(const json& t, const char* key, const char* f) {
  return fmt(f, t[std::string(key) + "_mean"].get<double>(),
             t[std::string(key) + "_std"].get<double>());
}

std::string per_arm(const json& t, const char* f) {
  std::string s;
  for (const auto& [arm, d] : t["ee_distance_per_arm_m"].items())
    s += (s.empty() ? "" : ", ") + arm + " " +
         fmt(f, d["mean"].get<double>(), d["std"].get<double>());
  return s.empty() ? "–" : s;
}

std::string run_line(const json& r) {
  const json& o = r["options"];
  const int runs = o["runs"].get<int>(), seed = o["first_seed"].get<int>();
  const bool ablation = o["objective_only"].get<bool>();
  std::ostringstream md;
  md << runs << " episodes per task (seeds " << seed << "–" << seed + runs - 1 << "), backend `"
     << o["backend"].get<std::string>() << "`"
     << (ablation ? " with the OD constraints dropped (NARRATE†)" : "");
  if (o["time_limit_s"].get<double>() > 0.0)
    md << ", " << fmt("%g", o["time_limit_s"].get<double>()) << " s sim time limit";
  md << ", commit `" << r["commit"].get<std::string>() << "`, " << r["date"].get<std::string>()
     << ", " << fmt("%.1f", r["wall_s"].get<double>() / 60.0) << " min wall";
  if (r.contains("shards"))
    md << " in all on " << r["shards"].size() << " shards with " << r["jobs"].get<int>()
       << " jobs (merged by `narrate bench merge`)";
  else
    md << " with " << r["jobs"].get<int>() << " jobs";
  md << ".\n\n";
  return md.str();
}

void table1(std::ostringstream& md, const json& r, const std::string& ours) {
  md << "## Table I: success rate and failures (%)\n\n| method |";
  for (const char* t : kPaperTasks) md << " " << t << " SR | Co/Pl/Cd |";
  md << "\n|---|";
  for (int i = 0; i < 6; ++i) md << "---|---|";
  md << "\n";
  for (const auto& row : kPaperTable1) {
    md << "| " << row.method << " (paper) |";
    for (int i = 0; i < 6; ++i)
      md << " " << row.sr[i] << " | " << row.co[i] << " / " << row.pl[i] << " / " << row.cd[i]
         << " |";
    md << "\n";
  }
  md << "| **" << ours << "** |";
  for (const char* t : kPaperTasks) {
    if (!r["tasks"].contains(t)) {
      md << " – | – |";
      continue;
    }
    const json& s = r["tasks"][t];
    md << " **" << fmt("%.0f", s["success_rate"].get<double>()) << "** | "
       << fmt("%.0f", s["co"].get<double>()) << " / " << fmt("%.0f", s["pl"].get<double>()) << " / "
       << fmt("%.0f", s["cd"].get<double>()) << " |";
  }
  md << "\n\n";
}

// Mean ± std of time and summed distance over the successful episodes of `tasks` together.
std::string group(const json& rows, std::initializer_list<const char*> tasks) {
  std::vector<double> t, d;
  for (const char* name : tasks) {
    const Stats s = stats_of(rows, name);
    t.insert(t.end(), s.time.begin(), s.time.end());
    d.insert(d.end(), s.dist.begin(), s.dist.end());
  }
  if (t.empty()) return " – | – |";
  return " " + fmt("%.1f±%.1f", mean(t), stdev(t)) + " | " + fmt("%.2f±%.2f", mean(d), stdev(d)) +
         " |";
}

void table2(std::ostringstream& md, const json& r, const std::string& ours) {
  md << "## Table II: time (s) and end-effector distance (m) of successful runs, mean ± std\n\n"
     << "| method | cubes + clean time | dist | wet time | dist | steak time | dist "
        "|\n|---|---|---|---|---|---|---|\n";
  for (const auto& row : kPaperTable2) {
    md << "| " << row.method << " (paper) |";
    for (const char* c : row.cols) md << " " << c << " |";
    md << "\n";
  }
  const json& rows = r["episodes"];
  md << "| **" << ours << "** |" << group(rows, {"stack", "pyramid", "l", "clean"})
     << group(rows, {"wet"}) << group(rows, {"steak"})
     << "\n\nThe distance is the end-effector path summed over the arms, as in the paper; the "
        "per-task table below gives it per arm too.\n\n";
}

// The paper's real-world table (NARRATE, 10 runs each; the two-arm tasks were not run there).
struct RealWorldRow {
  const char* task;
  const char* sr;
  const char* co_pl_cd;
};
const RealWorldRow kPaperRealWorld[] = {{"stack", "70", "30 / 0 / 0"},
                                        {"pyramid", "90", "0 / 10 / 0"},
                                        {"l", "70", "0 / 30 / 0"},
                                        {"clean", "90", "0 / 10 / 0"},
                                        {"wet", "–", "–"},
                                        {"steak", "–", "–"}};

std::string rates(const json& t) {
  return fmt("%.0f", t["success_rate"].get<double>()) + " | " + fmt("%.0f", t["co"].get<double>()) +
         " / " + fmt("%.0f", t["pl"].get<double>()) + " / " + fmt("%.0f", t["cd"].get<double>());
}

void perception_table(std::ostringstream& md, const json& r) {
  const bool beside = r.contains("beside");
  md << "## Perception in the loop\n\nThe plan is made on the cameras' estimate; the judge uses "
        "the truth.";
  if (beside)
    md << " Beside: `" << r["beside"]["from"].get<std::string>() << "` (commit `"
       << r["beside"]["commit"].get<std::string>() << "`"
       << (r["beside"]["perception"].get<bool>() ? ", perception" : ", ground truth") << ").";
  md << "\n\n| task | SR % | Co / Pl / Cd % | paper real world SR % | Co / Pl / Cd % |"
     << (beside ? " beside SR % | Co / Pl / Cd % |" : "")
     << " frames | latency ms (median) | error mm (median of medians) | error mm (max) | stale "
        "holds | real time × (median) |\n|---|---|---|---|---|"
     << (beside ? "---|---|" : "") << "---|---|---|---|---|---|\n";
  for (const json& name : r["options"]["tasks"]) {
    const std::string t = name.get<std::string>();
    const json& s = r["tasks"][t];
    md << "| " << t << " | " << rates(s) << " |";
    for (const auto& row : kPaperRealWorld)
      if (t == row.task) md << " " << row.sr << " | " << row.co_pl_cd << " |";
    if (beside) {
      const json& b = r["beside"]["tasks"];
      md << " " << (b.contains(t) ? rates(b[t]) : std::string("– | –")) << " |";
    }
    if (!s.contains("perception")) {
      md << " – | – | – | – | – | – |\n";
      continue;
    }
    const json& p = s["perception"];
    md << " " << p["frames"].get<long>() << " | "
       << fmt("%.1f", p["latency_ms_median"].get<double>()) << " | "
       << fmt("%.2f", p["position_error_mm_median"].get<double>()) << " | "
       << fmt("%.1f", p["position_error_mm_max"].get<double>()) << " | "
       << p["stale_waits"].get<long>() << " | "
       << fmt("%.2f", p["real_time_factor_median"].get<double>()) << " |\n";
  }
  md << "\nError: objects observed in a frame and not in a hand, against the truth at that "
        "instant (each run's median, then the median over the runs; the max over every frame of "
        "every run).\n\n";
}

void per_task_table(std::ostringstream& md, const json& r) {
  md << "## Per task\n\n| task | runs | SR % | Co % | Pl % | Cd % | time s | distance m | "
        "distance per arm m | failed seeds |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& name : r["options"]["tasks"]) {  // in the order given, not by name
    const std::string t = name.get<std::string>();
    const json& s = r["tasks"][t];
    std::string failed;
    for (const json& f : s["failed_seeds"])
      failed += (failed.empty() ? "" : " ") + std::to_string(f.get<unsigned>());
    md << "| " << t << " | " << s["runs"].get<int>() << " | "
       << fmt("%.0f", s["success_rate"].get<double>()) << " | "
       << fmt("%.0f", s["co"].get<double>()) << " | " << fmt("%.0f", s["pl"].get<double>()) << " | "
       << fmt("%.0f", s["cd"].get<double>()) << " | " << mean_std(s, "time_s", "%.1f±%.1f") << " | "
       << mean_std(s, "ee_distance_m", "%.2f±%.2f") << " | " << per_arm(s, "%.2f±%.2f") << " | "
       << (failed.empty() ? "–" : failed) << " |\n";
  }
}

}  // namespace

std::string results_md(const json& r) {
  const json& o = r["options"];
  const std::string ours = "this build (" + o["backend"].get<std::string>() +
                           (o["objective_only"].get<bool>() ? ", objective only" : "") +
                           (o.value("perception", false) ? ", perception in the loop" : "") + ")";
  std::ostringstream md;
  md << "# narrate bench\n\n" << run_line(r);
  table1(md, r, ours);
  table2(md, r, ours);
  if (o.value("perception", false)) perception_table(md, r);
  per_task_table(md, r);
  const json& p = r["progression"];
  md << "\nCo, Pl and Cd are not exclusive (a run can collide and fail). Sub-task progression: J ≤ "
     << p["eps1"].get<double>() << ", |ΔJ| ≤ " << p["eps2"].get<double>() << " for "
     << p["eps2_steps"].get<int>() << " MPC steps, t_max " << p["t_max_s"].get<double>()
     << " s. Judge thresholds:\n\n```\n"
     << r["thresholds_text"].get<std::string>() << "```\n";
  return md.str();
}

std::string summary_lines(const json& r) {
  std::ostringstream out;
  for (const json& name : r["options"]["tasks"]) {
    const std::string t = name.get<std::string>();
    const json& s = r["tasks"][t];
    out << t << ": SR " << fmt("%.0f", s["success_rate"].get<double>()) << " %, Co/Pl/Cd "
        << fmt("%.0f", s["co"].get<double>()) << "/" << fmt("%.0f", s["pl"].get<double>()) << "/"
        << fmt("%.0f", s["cd"].get<double>()) << " %, time "
        << mean_std(s, "time_s", "%.1f ± %.1f s") << ", distance "
        << mean_std(s, "ee_distance_m", "%.2f ± %.2f m");
    if (s["ee_distance_per_arm_m"].size() > 1) out << " (" << per_arm(s, "%.2f ± %.2f") << ")";
    out << "\n";
  }
  return out.str();
}

}  // namespace narrate::cli::bench
