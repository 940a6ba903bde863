// The one stop-signal handler: a real SIGINT or SIGTERM raised in this process is seen by
// requested(), wakes a waiter, makes fd() readable and reaches a forwarding listener.

#include <gtest/gtest.h>
#include <poll.h>

#include <atomic>
#include <csignal>
#include <stdexcept>
#include <thread>

#include "narrate/stop_signal/stop_signal.hpp"

namespace narrate {
namespace {

TEST(StopSignal, ARaisedSigintIsARequestUntilCleared) {
  StopSignal& stop = StopSignal::install();
  stop.clear();
  ASSERT_FALSE(stop.requested());  // the premise: nothing pending before the signal
  EXPECT_FALSE(stop.wait_for(0.0));
  ASSERT_EQ(std::raise(SIGINT), 0);  // the handler runs before raise() returns
  EXPECT_TRUE(stop.requested());
  EXPECT_EQ(stop.count(), 1);
  EXPECT_EQ(stop.last(), SIGINT);
  EXPECT_TRUE(stop.wait_for(0.0));
  EXPECT_TRUE(stop.wait_for(0.0)) << "a request stays for every waiter";
  pollfd p{stop.fd(), POLLIN, 0};
  EXPECT_EQ(::poll(&p, 1, 0), 1) << "fd() is readable while a stop is requested";
  ASSERT_EQ(std::raise(SIGTERM), 0);
  EXPECT_EQ(stop.count(), 2);
  EXPECT_EQ(stop.last(), SIGTERM);
  stop.clear();
  EXPECT_FALSE(stop.requested());
  EXPECT_EQ(stop.last(), 0);
  EXPECT_EQ(::poll(&p, 1, 0), 0) << "clear() drains the pipe";
  EXPECT_EQ(&StopSignal::install(), &stop) << "installed once per process";
}

TEST(StopSignal, AWaiterWakesWhenAnotherThreadGetsTheSignal) {
  StopSignal& stop = StopSignal::install();
  stop.clear();
  ASSERT_FALSE(stop.requested());
  std::thread raiser([] { std::raise(SIGTERM); });
  const bool woke = stop.wait_for(30.0);  // returns as soon as the byte is in the pipe
  raiser.join();
  EXPECT_TRUE(woke);
  EXPECT_EQ(stop.last(), SIGTERM);
  stop.clear();
  EXPECT_FALSE(stop.wait_for(0.02)) << "no request: the wait times out";
}

std::atomic<int> g_forwarded{0};
void note(int signo, void* context) noexcept {
  g_forwarded.store(signo);
  static_cast<std::atomic<int>*>(context)->fetch_add(1);
}

TEST(StopSignal, RequestsAreForwardedWhileAForwardLives) {
  StopSignal& stop = StopSignal::install();
  stop.clear();
  std::atomic<int> calls{0};
  {
    const StopSignal::Forward f = stop.forward(note, &calls);
    EXPECT_THROW((void)stop.forward(note, &calls), std::logic_error) << "one at a time";
    ASSERT_EQ(std::raise(SIGINT), 0);
    stop.request(SIGTERM);
    EXPECT_EQ(calls.load(), 2);
    EXPECT_EQ(g_forwarded.load(), SIGTERM);
  }
  ASSERT_EQ(std::raise(SIGINT), 0);
  EXPECT_EQ(calls.load(), 2) << "no forwarding after the Forward is gone";
  EXPECT_EQ(stop.count(), 3);
  stop.clear();
}

}  // namespace
}  // namespace narrate
