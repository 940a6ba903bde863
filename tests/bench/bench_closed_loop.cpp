// Closed-loop figures of the scripted plans (the paper's "expert as TP and OD" mode): success
// over seeds, sim time to success, end-effector distance, tracking error, MPC solve times and the
// real-time factor of the whole loop (MPC + trackers + physics), one task after another.
//
//   narrate_bench_closed_loop [--tasks stack,pyramid,l] [--seeds 1-20]

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "narrate/episode/step.hpp"
#include "narrate/runner/in_process.hpp"

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, sep);)
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> tasks = {"stack", "pyramid", "l"};
  unsigned first = 1, last = 20;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--tasks") {
      tasks = split(v, ',');
    } else if (a == "--seeds") {
      const auto dash = v.find('-');
      first = static_cast<unsigned>(std::stoul(v.substr(0, dash)));
      last =
          dash == std::string::npos ? first : static_cast<unsigned>(std::stoul(v.substr(dash + 1)));
    } else {
      std::fprintf(stderr, "usage: %s [--tasks stack,pyramid,l] [--seeds 1-20]\n", argv[0]);
      return 2;
    }
  }
  std::printf("%-8s %7s %4s %9s %9s %10s %10s %10s %7s\n", "task", "success", "Co", "time_s",
              "dist_m", "track_mm", "solve_ms", "solve_p99", "RTF");
  for (const std::string& task : tasks) {
    std::ifstream in(std::string(NARRATE_SOURCE_DIR) + "/prompts/plans/" + task + ".json");
    std::stringstream text;
    text << in.rdbuf();
    const auto plan =
        narrate::episode::parse_plan_file(text.str(), narrate::runner::task_arms(task), task);
    int ok = 0, co = 0, n = 0;
    std::vector<double> times, dists, track, solves, rtf;
    std::string failed;
    for (unsigned seed = first; seed <= last; ++seed, ++n) {
      narrate::runner::RunOptions o;
      o.task = task;
      o.seed = seed;
      o.plan = plan;
      const narrate::runner::RunResult r = narrate::runner::run_episode(o);
      if (r.success) {
        ++ok;
        times.push_back(r.time_s);
        dists.push_back(r.ee_distance_m);
      } else {
        failed += " " + std::to_string(seed);
      }
      co += r.collision;
      track.push_back(1e3 * r.statistics.tracking_rms());
      for (double s : r.statistics.mpc.solve_times) solves.push_back(1e3 * s);
      rtf.push_back(r.real_time_factor);
    }
    char rate[32];
    std::snprintf(rate, sizeof rate, "%d/%d", ok, n);
    std::printf("%-8s %7s %4d %9.1f %9.2f %10.2f %10.2f %10.2f %7.1f\n", task.c_str(), rate, co,
                median(times), median(dists), median(track), median(solves),
                percentile(solves, 0.99), median(rtf));
    if (!failed.empty()) std::printf("         failed seeds:%s\n", failed.c_str());
  }
  std::printf(
      "(medians over seeds; time and distance over successful episodes; solve times over "
      "every MPC step; RTF = sim time / wall time of the whole loop)\n");
  return 0;
}
