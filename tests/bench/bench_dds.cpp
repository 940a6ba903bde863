// Participant figures: the round trip of a state -> command exchange between two DDS
// participants in two processes on this host (the lockstep tracker loop's cost per tick), and
// the real-time factor of the multi-process Stack demo against the in-process run, same seed.
// The machine is shared, so the two compositions alternate `--repeats` times and the medians are
// compared.
//   narrate_bench_dds [--round-trips N] [--seed S] [--repeats R]

#include <narrate_msgs/EpisodePubSubTypes.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "narrate/dds/bus.hpp"

namespace {

using States = narrate_msgs::msg::RobotStates;
using Commands = narrate_msgs::msg::JointCommands;

narrate::dds::BusOptions bus(const std::string& name, const std::string& partition) {
  narrate::dds::BusOptions b;
  b.name = name;
  b.partition = partition;
  b.domain = 42;
  return b;
}

// The tracker's side, as the tracker participant answers: in the middleware's thread, every
// state with a command of the same tick (and a repeated state with the same command again).
int echo(const std::string& partition, long n) {
  narrate::dds::Bus b(bus("bench_echo", partition));
  narrate::dds::Writer<Commands, narrate_msgs::msg::JointCommandsPubSubType> out(
      b, "/tracker/command", narrate::dds::TopicKind::Stream);
  Commands c;
  c.arm_count(1);
  c.joint_count()[0] = 7;
  std::fill_n(c.torques().begin(), 16, 0.1);
  std::atomic<long> answered{0};
  narrate::dds::Subscription<States, narrate_msgs::msg::RobotStatesPubSubType> in(
      b, "/robot/state", narrate::dds::TopicKind::Stream, [&](const States& s) {
        c.tick(s.tick());
        out.write(c);
        if (static_cast<long>(s.tick()) + 1 > answered) answered = static_cast<long>(s.tick()) + 1;
      });
  while (answered < n) usleep(1000);
  usleep(100000);  // the last answer's way back
  return 0;
}

std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  pclose(p);
  return out;
}

double rtf_of(const std::string& out) {
  const auto end = out.find_last_not_of('\n');
  const auto start = out.rfind('\n', end);
  const auto j =
      nlohmann::json::parse(out.substr(start == std::string::npos ? 0 : start + 1, end - start));
  return j["real_time_factor"].get<double>();
}

}  // namespace

int main(int argc, char** argv) {
  long n = 5000;
  int seed = 1, repeats = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--round-trips")) n = std::atol(argv[i + 1]);
    if (!std::strcmp(argv[i], "--seed")) seed = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::max(1, std::atoi(argv[i + 1]));
  }
  const std::string partition = "bench-" + std::to_string(getpid());
  const long warm = 200;
  const pid_t child = fork();
  if (child == 0) _exit(echo(partition, n + warm));
  // The simulator's side, as the simulator participant runs plain ticks: the next state is
  // written from the middleware's thread as the command comes in.
  std::vector<double> us;
  {
    narrate::dds::Bus b(bus("bench_sim", partition));
    narrate::dds::Writer<States, narrate_msgs::msg::RobotStatesPubSubType> out(
        b, "/robot/state", narrate::dds::TopicKind::Stream);
    std::mutex m;
    std::condition_variable finished;
    long k = 0;
    States s;
    s.arm_count(1);
    s.joint_count()[0] = 7;
    std::fill_n(s.joint_positions().begin(), 16, 0.2);
    auto t0 = std::chrono::steady_clock::now();
    const auto send = [&] {
      s.tick(static_cast<unsigned long long>(k));
      t0 = std::chrono::steady_clock::now();
      out.write(s);
    };
    narrate::dds::Subscription<Commands, narrate_msgs::msg::JointCommandsPubSubType> in(
        b, "/tracker/command", narrate::dds::TopicKind::Stream, [&](const Commands& c) {
          std::lock_guard<std::mutex> lock(m);
          if (static_cast<long>(c.tick()) != k) return;
          const auto t1 = std::chrono::steady_clock::now();
          if (k >= warm) us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
          if (++k < n + warm)
            send();
          else
            finished.notify_one();
        });
    while (out.matched() < 1 || in.writers() < 1) usleep(1000);
    std::unique_lock<std::mutex> lock(m);
    send();
    // Discovery is not symmetric: the first states may go out before the echo's reader sees
    // this writer; such a tick is sent again (only ever before the measured ones).
    for (int attempt = 0; k < n + warm;) {
      const long before = k;
      finished.wait_for(lock, std::chrono::seconds(1));
      if (k == before && k < n + warm) {
        if (k >= warm || ++attempt > 30) {
          std::fprintf(stderr, "narrate_bench_dds: the echo stopped answering at tick %ld\n", k);
          return 1;
        }
        send();
      }
    }
  }
  waitpid(child, nullptr, 0);
  std::sort(us.begin(), us.end());
  std::printf(
      "state -> command round trip, two processes, %ld exchanges: median %.1f us, p99 %.1f us "
      "(target median <= 200 us)\n",
      n, us[us.size() / 2], us[us.size() * 99 / 100]);

  const std::string bin = NARRATE_BIN,
                    launch = std::string(NARRATE_SOURCE_DIR) + "/components/launch/stack.yaml";
  std::vector<double> single, multi;
  for (int r = 0; r < repeats; ++r) {
    single.push_back(
        rtf_of(run(bin + " run --task stack --seed " + std::to_string(seed) + " --json --quiet")));
    multi.push_back(rtf_of(run(bin + " launch " + launch + " --seed " + std::to_string(seed) +
                               " --json --partition " + partition + "-demo 2>/dev/null")));
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double in = median(single), out = median(multi);
  std::printf(
      "Stack seed %d real-time factor, median of %d alternating runs: in-process %.2fx, "
      "multi-process %.2fx, ratio %.2f (target >= 0.5)\n",
      seed, repeats, in, out, out / in);
  return 0;
}
