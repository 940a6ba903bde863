#include "narrate/stop_signal/stop_signal.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <system_error>

namespace narrate {
namespace {

// What the handler touches: lock-free atomics only (async-signal-safe).
std::atomic<int> g_count{0};
std::atomic<int> g_last{0};
std::atomic<int> g_write{-1};
std::atomic<const StopSignal::Forward*> g_forward{nullptr};
static_assert(std::atomic<int>::is_always_lock_free);
static_assert(std::atomic<const StopSignal::Forward*>::is_always_lock_free);

}  // namespace

void StopSignal::deliver(int signo) noexcept {
  const int saved = errno;  // a signal handler leaves errno as it found it
  g_count.fetch_add(1);
  g_last.store(signo);
  const unsigned char byte = 1;
  // A full pipe (64 KiB of requests) already says what another byte would.
  [[maybe_unused]] const auto n = ::write(g_write.load(), &byte, 1);
  if (const StopSignal::Forward* f = g_forward.load()) f->listener_(signo, f->context_);
  errno = saved;
}

StopSignal::StopSignal() {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC | O_NONBLOCK) != 0)
    throw std::system_error(errno, std::generic_category(), "stop signal: pipe");
  read_ = fds[0];
  g_write.store(fds[1]);
  struct sigaction sa {};
  sa.sa_handler = [](int signo) { deliver(signo); };
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // a read or write the signal interrupts goes on
  for (int s : {SIGINT, SIGTERM})
    if (sigaction(s, &sa, nullptr) != 0)
      throw std::system_error(errno, std::generic_category(), "stop signal: sigaction");
}

StopSignal& StopSignal::install() {
  static StopSignal instance;
  return instance;
}

bool StopSignal::requested() const noexcept { return g_count.load() > 0; }

int StopSignal::count() const noexcept { return g_count.load(); }

int StopSignal::last() const noexcept { return g_last.load(); }

bool StopSignal::wait_for(double timeout_s) const {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(std::max(0.0, timeout_s));
  for (;;) {
    if (requested()) return true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - Clock::now() + std::chrono::microseconds(999));
    pollfd p{read_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::max<long long>(0, left.count())));
    if (r > 0 || requested()) return requested() || (p.revents & POLLIN);
    if (r == 0) return false;
    if (errno != EINTR)
      throw std::system_error(errno, std::generic_category(), "stop signal: poll");
  }
}

void StopSignal::request(int signo) noexcept { deliver(signo); }

void StopSignal::clear() noexcept {
  unsigned char buf[256];
  while (::read(read_, buf, sizeof buf) > 0) {
  }
  g_count.store(0);
  g_last.store(0);
}

StopSignal::Forward::Forward(Listener listener, void* context)
    : listener_(listener), context_(context) {
  const Forward* none = nullptr;
  if (!g_forward.compare_exchange_strong(none, this))
    throw std::logic_error("stop signal: requests are already forwarded elsewhere");
}

StopSignal::Forward::~Forward() { g_forward.store(nullptr); }

StopSignal::Forward StopSignal::forward(Listener listener, void* context) {
  return Forward(listener, context);
}

}  // namespace narrate
