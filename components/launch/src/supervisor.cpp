// The Supervisor: one thread, one poll() loop over every child's stdout and stderr pipe and a
// self-pipe for stop requests; children are reaped with waitpid(pid, WNOHANG) on each turn (never
// waitpid(-1): the host process may have children of its own). spawn_child() is the only place
// narrate starts a process it supervises.

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "narrate/launch/launch.hpp"

extern char** environ;

namespace narrate::launch {
namespace {

using Clock = std::chrono::steady_clock;

// A line longer than this is forwarded in pieces rather than buffered without bound.
constexpr std::size_t kMaxLine = 1u << 20;
// How often children are checked for having exited while nothing is written.
constexpr int kPollMs = 20;
// After every child is reaped, how long to wait for the pipes to reach end of file.
constexpr auto kDrain = std::chrono::milliseconds(500);

// An owned file descriptor.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  Fd(Fd&& o) noexcept : fd_(o.release()) {}
  Fd& operator=(Fd&& o) noexcept {
    if (this != &o) reset(o.release());
    return *this;
  }
  ~Fd() { reset(); }
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }
  void reset(int fd = -1) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }

 private:
  int fd_ = -1;
};

std::pair<Fd, Fd> make_pipe() {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0)
    throw std::runtime_error(std::string("launch: pipe: ") + std::strerror(errno));
  return {Fd(fds[0]), Fd(fds[1])};
}

// One of a child's two output streams.
struct Stream {
  Fd fd;
  std::string partial;  // bytes after the last newline
  bool is_stderr = false;
};

// A running (or reaped) child.
struct Child {
  const ProcessSpec* spec = nullptr;
  pid_t pid = -1;  // also its process group id
  bool alive = false;
  bool interrupted = false;  // got SIGINT
  bool killed = false;       // got SIGKILL
  Clock::time_point started{}, kill_at{};
  Stream out, err;
  std::optional<std::string> verdict;  // with json: its latest JSON line, not yet forwarded
};

bool is_json_object(const std::string& line) {
  return !line.empty() && line.front() == '{' && nlohmann::json::accept(line);
}

// Starts `c.spec->argv` as a child: its own process group (a terminal's Ctrl-C reaches only the
// supervisor, which decides the order of shutdown), stdin from /dev/null (a background group
// reading the terminal would be stopped by SIGTTIN), stdout and stderr into non-blocking pipes,
// default signal dispositions and an empty mask whatever the supervisor has installed.
// Returns 0, or the error posix_spawn gave.
int spawn_child(Child& c) {
  auto [out_r, out_w] = make_pipe();
  auto [err_r, err_w] = make_pipe();
  sigset_t empty, defaults;
  sigemptyset(&empty);
  sigemptyset(&defaults);
  for (int s : {SIGINT, SIGTERM, SIGPIPE, SIGHUP, SIGQUIT, SIGCHLD}) sigaddset(&defaults, s);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, out_w.get(), STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, err_w.get(), STDERR_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr,
                           POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setsigmask(&attr, &empty);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  std::vector<char*> argv;
  for (const std::string& a : c.spec->argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const int rc = posix_spawn(&c.pid, argv[0], &fa, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    c.pid = -1;
    return rc;
  }
  c.alive = true;
  c.started = Clock::now();
  c.out.fd = std::move(out_r);
  c.err.fd = std::move(err_r);
  c.err.is_stderr = true;
  for (Stream* s : {&c.out, &c.err}) fcntl(s->fd.get(), F_SETFL, O_NONBLOCK);
  return 0;
}

ProcessExit exit_of(const Child& c, pid_t reaped, int status) {
  ProcessExit e;
  e.name = c.spec->name;
  e.pid = c.pid;
  e.episode = c.spec->episode;
  e.interrupted = c.interrupted;
  e.forced = c.killed;
  e.wall_s = std::chrono::duration<double>(Clock::now() - c.started).count();
  if (reaped > 0 && WIFEXITED(status)) {
    e.exited = true;
    e.code = WEXITSTATUS(status);
  } else if (reaped > 0 && WIFSIGNALED(status)) {
    e.signal = WTERMSIG(status);
  } else {
    e.exited = true;  // not our child any more (cannot happen): count as a failure
    e.code = kExitNodeFailed;
  }
  return e;
}

// One run of a Supervisor: the children, who ends the run, and the loop that watches them.
class Session {
 public:
  Session(const std::vector<ProcessSpec>& specs, const SupervisorOptions& options, int wake_fd,
          std::vector<pid_t>& live)
      : options_(options), wake_fd_(wake_fd), live_(live), children_(specs.size()) {
    for (std::size_t i = 0; i < specs.size(); ++i) {
      children_[i].spec = &specs[i];
      if (specs[i].episode) episode_ = &children_[i];
    }
  }

  LaunchOutcome run() {
    start_due();
    while (!finished()) {
      watch(kPollMs);
      reap();
      start_due();
      escalate();
    }
    for (Child& c : children_)
      for (Stream* s : {&c.out, &c.err}) {
        if (!s->partial.empty()) forward(c, s->is_stderr, std::exchange(s->partial, {}));
        s->fd.reset();
      }
    if (batch() && !stopping_) outcome_.cause = LaunchOutcome::Cause::BatchDone;
    // The verdict is the very last stdout line of a launch.
    if (episode_ && episode_->verdict) {
      outcome_.verdict = episode_->verdict;
      if (options_.print_verdict) options_.out(*episode_->verdict);
    }
    return std::move(outcome_);
  }

 private:
  bool batch() const { return episode_ == nullptr; }
  void say(const std::string& m) { options_.err("[" + options_.tag + "] " + m); }

  void forward(Child& c, bool is_stderr, const std::string& line) {
    const std::string prefix = "[" + c.spec->name + "] ";
    if (is_stderr) return options_.err(prefix + line);
    if (options_.json && (c.spec->episode || batch()) && is_json_object(line)) {
      // Only the last one is the verdict: an earlier JSON line is forwarded when a later comes.
      if (c.verdict) options_.out(prefix + *c.verdict);
      c.verdict = line;
      return;
    }
    options_.out(prefix + line);
  }

  void read_stream(Child& c, Stream& s) {
    char buf[65536];
    for (;;) {
      const ssize_t n = ::read(s.fd.get(), buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
      if (n <= 0) {  // end of file (or an error, treated alike)
        if (!s.partial.empty()) forward(c, s.is_stderr, std::exchange(s.partial, {}));
        s.fd.reset();
        return;
      }
      s.partial.append(buf, static_cast<std::size_t>(n));
      std::size_t start = 0;
      for (std::size_t nl; (nl = s.partial.find('\n', start)) != std::string::npos; start = nl + 1)
        forward(c, s.is_stderr, s.partial.substr(start, nl - start));
      s.partial.erase(0, start);
      if (s.partial.size() > kMaxLine) forward(c, s.is_stderr, std::exchange(s.partial, {}));
    }
  }

  std::size_t running() const {
    std::size_t n = 0;
    for (const Child& c : children_) n += c.alive ? 1 : 0;
    return n;
  }

  // A launch starts everyone at once; a batch its next jobs while fewer than max_running run.
  void start_due() {
    const std::size_t limit = batch() && options_.max_running > 0
                                  ? static_cast<std::size_t>(options_.max_running)
                                  : children_.size();
    while (!stopping_ && next_ < children_.size() && running() < limit) {
      Child& c = children_[next_++];
      if (const int rc = spawn_child(c); rc != 0) {
        end_run(LaunchOutcome::Cause::StartFailed, kExitNodeFailed, c.spec->name,
                "cannot start \"" + c.spec->name + "\" (" + c.spec->argv[0] +
                    "): " + std::strerror(rc) + "; stopping all");
        return;
      }
      live_.push_back(c.pid);
    }
  }

  // Everyone is reaped and nothing more will start, and the pipes reached their end (or the
  // drain time after the last reaping is over).
  bool finished() {
    if (running() > 0 || (!stopping_ && next_ < children_.size())) return false;
    if (!drain_until_) drain_until_ = Clock::now() + kDrain;
    for (const Child& c : children_)
      if (c.out.fd.get() >= 0 || c.err.fd.get() >= 0) return Clock::now() >= *drain_until_;
    return true;
  }

  // Waits up to `ms` for output or a stop request, and takes what came.
  void watch(int ms) {
    std::vector<pollfd> fds{{wake_fd_, POLLIN, 0}};
    std::vector<std::pair<Child*, Stream*>> owners{{nullptr, nullptr}};
    for (Child& c : children_)
      for (Stream* s : {&c.out, &c.err})
        if (s->fd.get() >= 0) {
          fds.push_back({s->fd.get(), POLLIN, 0});
          owners.emplace_back(&c, s);
        }
    if (::poll(fds.data(), fds.size(), ms) < 0 && errno != EINTR)
      throw std::runtime_error(std::string("launch: poll: ") + std::strerror(errno));
    if (fds[0].revents & POLLIN) take_stop_requests();
    for (std::size_t i = 1; i < fds.size(); ++i)
      if (fds[i].revents & (POLLIN | POLLHUP | POLLERR))
        read_stream(*owners[i].first, *owners[i].second);
  }

  void take_stop_requests() {
    unsigned char sig = 0;
    while (::read(wake_fd_, &sig, 1) == 1) {
      if (!stopping_) {
        end_run(LaunchOutcome::Cause::Interrupted, 128 + sig, "",
                std::string("got ") + (sig == SIGTERM ? "SIGTERM" : "SIGINT") +
                    "; stopping all (again to kill at once)");
      } else {
        signal_all(SIGKILL);
      }
    }
  }

  void reap() {
    for (Child& c : children_) {
      if (!c.alive) continue;
      int status = 0;
      const pid_t r = ::waitpid(c.pid, &status, WNOHANG);
      if (r == 0 || (r < 0 && errno == EINTR)) continue;
      c.alive = false;
      std::erase(live_, c.pid);
      // Whatever it left in its group (a grandchild holding a pipe open) goes with it.
      ::kill(-c.pid, SIGKILL);
      // Drain what it wrote before it went, so its last lines come before the launch's message.
      for (Stream* s : {&c.out, &c.err})
        if (s->fd.get() >= 0) read_stream(c, *s);
      ProcessExit e = exit_of(c, r, status);
      e.verdict = c.verdict;
      if (batch() && c.verdict) c.verdict.reset();  // given with its exit, not forwarded later
      if (options_.on_exit) options_.on_exit(e);
      decide(c, e);
      outcome_.exits.push_back(std::move(e));
    }
  }

  // Whether `e` ends the run: the episode's exit does, another process's failure does; in a
  // batch no single job does.
  void decide(const Child& c, const ProcessExit& e) {
    if (stopping_ || batch()) return;
    if (c.spec->episode) {
      const int code = e.exited ? e.code : 128 + e.signal;
      end_run(LaunchOutcome::Cause::EpisodeEnded, code, e.name,
              e.exited ? "" : "episode node \"" + e.name + "\" " + e.describe());
    } else if (!e.exited || e.code != 0) {
      // Exit 2 is bad input (the launch file gave the node bad flags): the launch's too, so
      // the code does not depend on which node noticed first.
      const int code = e.exited && e.code == kExitBadInput ? kExitBadInput : kExitNodeFailed;
      end_run(
          LaunchOutcome::Cause::NodeFailed, code, e.name,
          "node \"" + e.name + "\" " + e.describe() + " before the episode ended; stopping all");
    }
    // A node that exits 0 first is done with its part (the episode is ending): nothing to say
    // until the run's last line.
  }

  void signal_all(int sig) {
    const auto now = Clock::now();
    for (Child& c : children_) {
      if (!c.alive) continue;
      if (sig == SIGKILL) {
        if (!c.killed) ::kill(-c.pid, SIGKILL);
        c.killed = true;
      } else if (!c.interrupted) {
        ::kill(-c.pid, sig);
        c.interrupted = true;
        c.kill_at = now + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(options_.stop_grace_s));
      }
    }
  }

  void end_run(LaunchOutcome::Cause cause, int code, const std::string& node,
               const std::string& message) {
    stopping_ = true;
    outcome_.cause = cause;
    outcome_.exit_code = code;
    outcome_.node = node;
    outcome_.message = message;
    if (!message.empty()) say(message);
    signal_all(SIGINT);
  }

  // SIGKILL for whoever outlived the grace period after its SIGINT.
  void escalate() {
    const auto now = Clock::now();
    for (Child& c : children_)
      if (c.alive && c.interrupted && !c.killed && now >= c.kill_at) {
        char grace[32];
        std::snprintf(grace, sizeof grace, "%.1f", options_.stop_grace_s);
        say("\"" + c.spec->name + "\" did not stop within " + grace +
            " s of SIGINT; sending SIGKILL");
        ::kill(-c.pid, SIGKILL);
        c.killed = true;
      }
  }

  const SupervisorOptions& options_;
  int wake_fd_;
  std::vector<pid_t>& live_;
  std::vector<Child> children_;  // one per spec, never resized (children point at specs)
  Child* episode_ = nullptr;     // null: a batch
  std::size_t next_ = 0;         // the next child to start
  bool stopping_ = false;
  std::optional<Clock::time_point> drain_until_;
  LaunchOutcome outcome_;
};

}  // namespace

std::string ProcessExit::describe() const {
  if (exited) return "exited with status " + std::to_string(code);
  const char* what = strsignal(signal);
  return "was killed by signal " + std::to_string(signal) +
         (what ? std::string(" (") + what + ")" : "");
}

bool ProcessExit::clean() const {
  if (forced) return false;
  if (exited && (code == 0 || episode)) return true;
  return interrupted && ((!exited && signal == SIGINT) || (exited && code == 128 + SIGINT));
}

Supervisor::Supervisor(std::vector<ProcessSpec> processes, SupervisorOptions options)
    : processes_(std::move(processes)), options_(std::move(options)) {
  int episodes = 0;
  for (const ProcessSpec& p : processes_) {
    if (p.argv.empty() || p.argv[0].empty())
      throw std::invalid_argument("launch: process \"" + p.name + "\" has no argv");
    episodes += p.episode ? 1 : 0;
  }
  if (episodes > 1)
    throw std::invalid_argument("launch: at most one process may be the episode, found " +
                                std::to_string(episodes));
  if (options_.max_running < 0)
    throw std::invalid_argument("launch: max_running must be >= 0, got " +
                                std::to_string(options_.max_running));
  if (!options_.out) options_.out = [](const std::string& l) { std::cout << l << std::endl; };
  if (!options_.err) options_.err = [](const std::string& l) { std::cerr << l << std::endl; };
  int fds[2];
  if (pipe2(fds, O_CLOEXEC | O_NONBLOCK) != 0)
    throw std::runtime_error(std::string("launch: pipe: ") + std::strerror(errno));
  wake_read_ = fds[0];
  wake_write_ = fds[1];
}

Supervisor::~Supervisor() {
  // Only when run() threw half-way: nothing may outlive the launcher.
  for (pid_t pid : live_) {
    ::kill(-pid, SIGKILL);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  ::close(wake_read_);
  ::close(wake_write_);
}

void Supervisor::request_stop(int signo) noexcept {
  const unsigned char byte = static_cast<unsigned char>(signo);
  const int saved = errno;  // a signal handler must leave errno as it found it
  [[maybe_unused]] const auto n = ::write(wake_write_, &byte, 1);
  errno = saved;
}

LaunchOutcome Supervisor::run() { return Session(processes_, options_, wake_read_, live_).run(); }

// ---------------------------------------------------------------------------------------------

StopOnSignals::StopOnSignals(Supervisor& supervisor)
    : forward_(StopSignal::install().forward(
          [](int signo, void* s) noexcept { static_cast<Supervisor*>(s)->request_stop(signo); },
          &supervisor)) {
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, &old_pipe_);
}

StopOnSignals::~StopOnSignals() { sigaction(SIGPIPE, &old_pipe_, nullptr); }

}  // namespace narrate::launch
