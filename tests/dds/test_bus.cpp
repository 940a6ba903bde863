// The DDS layer of the participants: a best-effort lockstep hop whose sample is lost is asked
// for again; a Subscription hands samples over as they arrive and notices its writers leaving.

#include <gtest/gtest.h>
#include <narrate_msgs/EpisodePubSubTypes.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "narrate/dds/bus.hpp"

namespace narrate::dds {
namespace {

using States = msg::RobotStates;
using Commands = msg::JointCommands;
using StatesPubSub = msg::RobotStatesPubSubType;
using CommandsPubSub = msg::JointCommandsPubSubType;

BusOptions options(const std::string& name, const std::string& test) {
  BusOptions o;
  o.domain = 77;
  o.partition = "test-bus-" + test + "-" + std::to_string(getpid());
  o.name = name;
  return o;
}

template <class Ready>
void wait_until(Ready ready) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!ready()) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "the participants did not match";
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

TEST(Bus, AStreamSampleThatIsLostIsAskedForAgain) {
  // The tracker's side drops its first answer (as a lost sample would be): the simulator's
  // side asks again and gets the answer; nothing hangs.
  Bus tracker_bus(options("tracker", "ask"));
  Bus sim_bus(options("sim", "ask"));
  Writer<Commands, CommandsPubSub> commands(tracker_bus, "/tracker/command", TopicKind::Stream);
  std::atomic<int> requests{0};
  Subscription<States, StatesPubSub> states(tracker_bus, "/robot/state", TopicKind::Stream,
                                            [&](const States& s) {
                                              if (requests++ == 0) return;  // "lost"
                                              Commands c;
                                              c.tick(s.tick());
                                              commands.write(c);
                                            });
  Writer<States, StatesPubSub> out(sim_bus, "/robot/state", TopicKind::Stream);
  Reader<Commands, CommandsPubSub> in(sim_bus, "/tracker/command", TopicKind::Stream);
  wait_until([&] {
    return out.matched() >= 1 && in.writers() >= 1 && commands.matched() >= 1 &&
           states.writers() >= 1;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // discovery is not symmetric
  States s;
  s.tick(5);
  out.write(s);
  int asked = 0;
  std::optional<Commands> got;
  while (!got && asked < 200) {  // what the simulator does: ask again when the answer is late
    try {
      got = in.wait_for([](const Commands& c) { return c.tick() == 5; },
                        [](const Commands& c) { return c.tick() < 5; }, "the tracker", 0.05);
    } catch (const PeerLost&) {
      ++asked;
      out.write(s);
    }
  }
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->tick(), 5u);
  EXPECT_GE(asked, 1);
  EXPECT_GE(requests.load(), 2);
}

TEST(Bus, AWaitWithoutAskingAgainTimesOutNamingThePeerAndTopic) {
  Bus a(options("a", "timeout"));
  Reader<Commands, CommandsPubSub> in(a, "/tracker/command", TopicKind::Stream);
  try {
    in.wait_for([](const Commands&) { return true; }, {}, "the tracker participant", 0.1);
    FAIL() << "expected PeerLost";
  } catch (const PeerLost& e) {
    EXPECT_NE(std::string(e.what()).find("the tracker participant"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("/tracker/command"), std::string::npos);
  }
}

TEST(Bus, ASubscriptionHandsEverySampleOverInOrderAsItArrives) {
  // (Between two processes the handler runs in the middleware's thread; within one, Fast DDS
  // calls it from the writer's.)
  Bus reader_bus(options("reader", "thread"));
  Bus writer_bus(options("writer", "thread"));
  std::mutex m;
  std::vector<unsigned long long> ticks;
  Subscription<States, StatesPubSub> sub(reader_bus, "/robot/state/mpc_tick", TopicKind::Lockstep,
                                         [&](const States& s) {
                                           std::lock_guard<std::mutex> lock(m);
                                           ticks.push_back(s.tick());
                                         });
  Writer<States, StatesPubSub> out(writer_bus, "/robot/state/mpc_tick", TopicKind::Lockstep);
  wait_until([&] { return out.matched() >= 1 && sub.writers() >= 1; });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (unsigned long long k = 0; k < 20; ++k) {
    States s;
    s.tick(k);
    out.write(s);
  }
  out.flush(5.0);
  wait_until([&] {
    std::lock_guard<std::mutex> lock(m);
    return ticks.size() >= 20;
  });
  std::lock_guard<std::mutex> lock(m);
  for (unsigned long long k = 0; k < 20; ++k) EXPECT_EQ(ticks[k], k);
  EXPECT_TRUE(sub.lost().empty());
}

TEST(Bus, ASubscriptionNoticesItsWriterLeaving) {
  Bus reader_bus(options("reader", "leave"));
  Subscription<States, StatesPubSub> sub(reader_bus, "/robot/state", TopicKind::Stream,
                                         [](const States&) {});
  {
    Bus writer_bus(options("writer", "leave"));
    Writer<States, StatesPubSub> out(writer_bus, "/robot/state", TopicKind::Stream);
    wait_until([&] { return sub.writers() >= 1; });
    EXPECT_TRUE(sub.lost().empty());
  }
  wait_until([&] { return !sub.lost().empty(); });
  EXPECT_EQ(sub.writers(), 0);
}

}  // namespace
}  // namespace narrate::dds
