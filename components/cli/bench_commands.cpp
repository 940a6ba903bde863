// narrate bench: the paper's Tables I and II measured here. Every episode is a `narrate run`
// child process (isolated: a crash or a hang costs one episode, not the benchmark), run
// --jobs at a time; the results go to DIR/results.json and DIR/results.md.

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cli.hpp"
#include "narrate/core/error.hpp"
#include "narrate/episode/executive.hpp"
#include "narrate/sim/checkers.hpp"
#include "narrate/sim/scenes.hpp"

extern char** environ;

namespace narrate::cli {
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

struct Episode {
  std::string task;
  unsigned seed = 0;
  json verdict;  // the run's last line, or {"error": ...}
  double wall_s = 0.0;
};

// One `narrate run` child: its stdout is collected; the last line is its verdict.
struct Child {
  pid_t pid = -1;
  int out = -1;
  std::string text;
  Episode* episode = nullptr;
  std::chrono::steady_clock::time_point start;
};

Child spawn_run(const std::vector<std::string>& args) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("bench: pipe failed");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  posix_spawn_file_actions_addclose(&fa, fds[1]);
  std::vector<char*> argv;
  static std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  argv.push_back(self.data());
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  Child c;
  const int rc = posix_spawn(&c.pid, self.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    throw std::runtime_error("bench: cannot start " + self);
  }
  c.out = fds[0];
  c.start = std::chrono::steady_clock::now();
  return c;
}

struct Stats {
  int runs = 0, success = 0, co = 0, pl = 0, cd = 0, errors = 0;
  std::vector<double> time, dist;
  std::vector<unsigned> failed;
};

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

std::string git_commit() {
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

int bench(const std::vector<std::string>& args) {
  std::string tasks_arg = "stack,pyramid,l,clean,wet,steak", out_dir = "bench-results",
              llm = "offline";
  std::string model, base_url;
  int runs = 50, seed = 1, jobs = 2;
  bool objective_only = false;
  ArgParser p(
      "bench",
      "Runs N episodes per task (seeds S .. S+N-1) from the paper's queries and reports\n"
      "the paper's Tables I and II: success rate, Co/Pl/Cd failure rates, mean and std of\n"
      "time and end-effector distance of the successful runs, with the paper's rows beside.\n"
      "Each episode is a `narrate run` process; --jobs of them run at once.");
  p.option("--tasks", "LIST", "comma-separated (default stack,pyramid,l,clean,wet,steak)",
           &tasks_arg);
  p.option("--runs", "N", "episodes per task (default 50)", &runs);
  p.option("--seed", "S", "first seed (default 1)", &seed);
  p.option("--llm", "BACKEND", "offline (default) or openai (replay needs one cassette per run)",
           &llm);
  p.option("--model", "NAME", "openai: the model", &model);
  p.option("--base-url", "URL", "openai: the server", &base_url);
  p.flag("--objective-only", "drop the OD constraints (the NARRATE† ablation)", &objective_only);
  p.option("--jobs", "J", "episodes at once (default 2: this machine's cores)", &jobs);
  p.option("--out", "DIR", "where results.json and results.md go (default bench-results)",
           &out_dir);
  if (!p.parse(args)) return kExitOk;
  if (runs < 1) throw UsageError{"--runs must be >= 1"};
  if (seed < 0) throw UsageError{"--seed must be >= 0"};
  if (jobs < 1 || jobs > 64) throw UsageError{"--jobs must be 1 .. 64"};
  if (llm == "replay")
    throw UsageError{"--llm replay replays one episode: use narrate run --cassette"};
  if (llm != "offline" && llm != "openai") throw UsageError{"--llm must be offline or openai"};
  std::vector<std::string> tasks;
  {
    std::stringstream ss(tasks_arg);
    for (std::string t; std::getline(ss, t, ',');) {
      if (t.empty()) continue;
      tasks.push_back(sim::task_name(sim::parse_task(t)));  // names the valid ones when wrong
    }
  }
  if (tasks.empty()) throw UsageError{"--tasks is empty"};
  std::filesystem::create_directories(out_dir);

  std::vector<Episode> episodes;
  for (const auto& t : tasks)
    for (int k = 0; k < runs; ++k)
      episodes.push_back({t, static_cast<unsigned>(seed + k), {}, 0.0});
  std::vector<std::string> common = {"--json", "--quiet", "--llm", llm};
  if (!model.empty()) common.insert(common.end(), {"--model", model});
  if (!base_url.empty()) common.insert(common.end(), {"--base-url", base_url});
  if (objective_only) common.push_back("--objective-only");

  std::cout << "narrate bench: " << tasks.size() << " tasks x " << runs << " runs, backend " << llm
            << (objective_only ? " (objective only)" : "") << ", " << jobs << " at a time\n"
            << std::flush;
  const std::string commit = git_commit();  // what the episodes run, not what HEAD is at the end
  const auto wall0 = std::chrono::steady_clock::now();
  std::vector<Child> running;
  std::size_t next = 0, done = 0;
  while (done < episodes.size()) {
    while (next < episodes.size() && static_cast<int>(running.size()) < jobs) {
      Episode& e = episodes[next++];
      std::vector<std::string> a = {"run", "--task", e.task, "--seed", std::to_string(e.seed)};
      a.insert(a.end(), common.begin(), common.end());
      Child c = spawn_run(a);
      c.episode = &e;
      running.push_back(c);
    }
    // Wait for any child; drain the pipes of all so none blocks on a full pipe.
    bool progressed = false;
    for (std::size_t i = 0; i < running.size(); ++i) {
      int status = 0;
      const pid_t r = waitpid(running[i].pid, &status, WNOHANG);
      char buf[8192];
      // Non-blocking drain: the child may still be writing.
      fd_set set;
      FD_ZERO(&set);
      FD_SET(running[i].out, &set);
      timeval tv{0, 0};
      while (select(running[i].out + 1, &set, nullptr, nullptr, &tv) > 0) {
        const ssize_t n = read(running[i].out, buf, sizeof buf);
        if (n <= 0) break;
        running[i].text.append(buf, static_cast<std::size_t>(n));
        FD_ZERO(&set);
        FD_SET(running[i].out, &set);
      }
      if (r != running[i].pid) continue;
      // Reaped: read what is left and parse (finish() waits again, so mark it reaped).
      ssize_t n;
      while ((n = read(running[i].out, buf, sizeof buf)) > 0)
        running[i].text.append(buf, static_cast<std::size_t>(n));
      close(running[i].out);
      running[i].out = -1;
      Child c = running[i];
      c.episode->wall_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - c.start).count();
      const auto end = c.text.find_last_not_of('\n');
      std::string last;
      if (end != std::string::npos) {
        const auto start = c.text.rfind('\n', end);
        last = c.text.substr(start == std::string::npos ? 0 : start + 1,
                             end - (start == std::string::npos ? 0 : start + 1) + 1);
      }
      try {
        c.episode->verdict = json::parse(last);
        if (!c.episode->verdict.is_object() || !c.episode->verdict.contains("success"))
          throw std::runtime_error("");
      } catch (const std::exception&) {
        const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        c.episode->verdict = {
            {"error", "the run ended without a verdict (exit " + std::to_string(code) + ")"}};
      }
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
      --i;
      ++done;
      progressed = true;
      const Episode& e = *c.episode;
      std::cout << "[" << done << "/" << episodes.size() << "] " << e.task << " seed " << e.seed
                << ": ";
      if (e.verdict.contains("error")) {
        std::cout << "ERROR " << e.verdict["error"].get<std::string>();
      } else {
        std::cout << (e.verdict["success"].get<bool>() ? "success" : "failed")
                  << fmt(" %.1f s", e.verdict.value("time_s", 0.0))
                  << (e.verdict.value("collision", false) ? " Co" : "")
                  << (e.verdict.value("code_failure", false) ? " Cd" : "");
      }
      std::cout << fmt("  (%.1f s wall)", e.wall_s) << "\n" << std::flush;
    }
    if (!progressed) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  // Aggregate per task.
  std::map<std::string, Stats> stats;
  json per_episode = json::array();
  for (const auto& e : episodes) {
    Stats& s = stats[e.task];
    ++s.runs;
    json row = {{"task", e.task}, {"seed", e.seed}, {"wall_s", e.wall_s}};
    if (e.verdict.contains("error")) {
      ++s.errors;
      ++s.pl;
      s.failed.push_back(e.seed);
      row["error"] = e.verdict["error"];
    } else {
      const bool ok = e.verdict["success"].get<bool>();
      s.success += ok;
      s.co += e.verdict.value("collision", false);
      s.cd += e.verdict.value("code_failure", false);
      s.pl += !ok && !e.verdict.value("code_failure", false);
      if (ok) {
        s.time.push_back(e.verdict["time_s"].get<double>());
        s.dist.push_back(e.verdict["ee_distance_m"].get<double>());
      } else {
        s.failed.push_back(e.seed);
      }
      for (const char* k : {"success", "collision", "planning_failure", "code_failure", "time_s",
                            "ee_distance_m", "reasons", "real_time_factor"})
        if (e.verdict.contains(k)) row[k] = e.verdict[k];
    }
    per_episode.push_back(row);
  }

  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  const episode::Progression prog;
  json results = {{"backend", llm},
                  {"objective_only", objective_only},
                  {"runs_per_task", runs},
                  {"first_seed", seed},
                  {"commit", commit},
                  {"date", date},
                  {"wall_s", wall},
                  {"jobs", jobs},
                  {"progression",
                   {{"eps1", prog.objective_epsilon},
                    {"eps2", prog.delta_epsilon},
                    {"eps2_steps", prog.delta_steps},
                    {"t_max_s", prog.max_time}}}};
  json th = json::object();
  for (const auto& [name, value] : sim::Thresholds{}.entries()) th[name] = value;
  results["thresholds"] = th;
  json per_task = json::object();
  for (const auto& t : tasks) {
    const Stats& s = stats[t];
    per_task[t] = {{"runs", s.runs},
                   {"success_rate", pct(s.success, s.runs)},
                   {"co", pct(s.co, s.runs)},
                   {"pl", pct(s.pl, s.runs)},
                   {"cd", pct(s.cd, s.runs)},
                   {"errors", s.errors},
                   {"time_s_mean", mean(s.time)},
                   {"time_s_std", stdev(s.time)},
                   {"ee_distance_m_mean", mean(s.dist)},
                   {"ee_distance_m_std", stdev(s.dist)},
                   {"failed_seeds", s.failed}};
  }
  results["tasks"] = per_task;
  results["episodes"] = per_episode;
  std::ofstream(out_dir + "/results.json") << results.dump(2) << "\n";

  // results.md: Table I and Table II in the paper's layout, the paper's rows first.
  const std::string ours =
      std::string("this build (") + llm + (objective_only ? ", objective only" : "") + ")";
  std::ostringstream md;
  md << "# narrate bench\n\n"
     << runs << " episodes per task (seeds " << seed << "–" << seed + runs - 1 << "), backend `"
     << llm << "`" << (objective_only ? " with the OD constraints dropped (NARRATE†)" : "")
     << ", commit `" << commit << "`, " << date << ", " << fmt("%.0f", wall / 60.0)
     << " min wall with " << jobs
     << " jobs.\n\n## Table I: success rate and failures (%)\n\n| method |";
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
    if (!stats.count(t)) {
      md << " – | – |";
      continue;
    }
    const Stats& s = stats[t];
    md << " **" << fmt("%.0f", pct(s.success, s.runs)) << "** | " << fmt("%.0f", pct(s.co, s.runs))
       << " / " << fmt("%.0f", pct(s.pl, s.runs)) << " / " << fmt("%.0f", pct(s.cd, s.runs))
       << " |";
  }
  md << "\n\n## Table II: time (s) and end-effector distance (m) of successful runs, mean ± std\n\n"
     << "| method | cubes + clean time | dist | wet time | dist | steak time | dist "
        "|\n|---|---|---|---|---|---|---|\n";
  for (const auto& row : kPaperTable2) {
    md << "| " << row.method << " (paper) |";
    for (const char* c : row.cols) md << " " << c << " |";
    md << "\n";
  }
  const auto group = [&](std::initializer_list<const char*> names) {
    std::vector<double> t, d;
    for (const char* n : names)
      if (stats.count(n)) {
        t.insert(t.end(), stats[n].time.begin(), stats[n].time.end());
        d.insert(d.end(), stats[n].dist.begin(), stats[n].dist.end());
      }
    if (t.empty()) return std::string(" – | – |");
    return " " + fmt("%.1f±%.1f", mean(t), stdev(t)) + " | " + fmt("%.2f±%.2f", mean(d), stdev(d)) +
           " |";
  };
  md << "| **" << ours << "** |" << group({"stack", "pyramid", "l", "clean"}) << group({"wet"})
     << group({"steak"}) << "\n\n";
  md << "## Per task\n\n| task | runs | SR % | Co % | Pl % | Cd % | time s | distance m | failed "
        "seeds |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& t : tasks) {
    const Stats& s = stats[t];
    std::string failed;
    for (unsigned f : s.failed) failed += (failed.empty() ? "" : " ") + std::to_string(f);
    md << "| " << t << " | " << s.runs << " | " << fmt("%.0f", pct(s.success, s.runs)) << " | "
       << fmt("%.0f", pct(s.co, s.runs)) << " | " << fmt("%.0f", pct(s.pl, s.runs)) << " | "
       << fmt("%.0f", pct(s.cd, s.runs)) << " | " << fmt("%.1f±%.1f", mean(s.time), stdev(s.time))
       << " | " << fmt("%.2f±%.2f", mean(s.dist), stdev(s.dist)) << " | "
       << (failed.empty() ? "–" : failed) << " |\n";
  }
  md << "\nCo, Pl and Cd are not exclusive (a run can collide and fail). Sub-task progression: J ≤ "
     << prog.objective_epsilon << ", |ΔJ| ≤ " << prog.delta_epsilon << " for " << prog.delta_steps
     << " MPC steps, t_max " << prog.max_time << " s. Judge thresholds:\n\n```\n"
     << sim::Thresholds{}.to_string() << "```\n";
  std::ofstream(out_dir + "/results.md") << md.str();

  std::cout << "\n";
  for (const auto& t : tasks) {
    const Stats& s = stats[t];
    std::cout << t << ": SR " << fmt("%.0f", pct(s.success, s.runs)) << " %, Co/Pl/Cd "
              << fmt("%.0f", pct(s.co, s.runs)) << "/" << fmt("%.0f", pct(s.pl, s.runs)) << "/"
              << fmt("%.0f", pct(s.cd, s.runs)) << " %, time "
              << fmt("%.1f ± %.1f s", mean(s.time), stdev(s.time)) << ", distance "
              << fmt("%.2f ± %.2f m", mean(s.dist), stdev(s.dist)) << "\n";
  }
  std::cout << "wall " << fmt("%.1f", wall / 60.0) << " min; wrote " << out_dir
            << "/results.json and " << out_dir << "/results.md\n";
  return kExitOk;
}

}  // namespace

void register_bench_commands(Registry& registry) {
  registry.add({{"bench"}, "the paper's benchmark: N episodes per task, Tables I and II", bench});
}

}  // namespace narrate::cli
