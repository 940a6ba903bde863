#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>

#include "any_topic.hpp"
#include "narrate/core/error.hpp"
#include "narrate/dds/bus.hpp"
#include "narrate/introspect/introspect.hpp"
#include "narrate/nodes/topics.hpp"

namespace narrate::introspect {
namespace {

// JSON lines handed over from the middleware's thread.
struct Lines {
  std::mutex mutex;
  std::condition_variable arrived;
  std::deque<std::string> queue;
  void push(std::string line) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      queue.push_back(std::move(line));
    }
    arrived.notify_one();
  }
};

}  // namespace

long echo_topic(const Where& where, const std::string& topic, long count, double timeout_s,
                const std::function<void(const std::string&)>& out,
                const std::function<bool()>& stop) {
  const nodes::TopicSpec* t = nodes::find_topic(topic);
  if (!t) {
    std::string known;
    for (const auto& s : nodes::run_topics()) known += "\n  " + s.name + "  (" + s.type + ")";
    throw InputError("topic echo: \"" + topic + "\" is not a topic of a run; they are:" + known);
  }
  dds::BusOptions b;
  b.domain = where.domain;
  b.partition = where.partition;
  b.name = "narrate_topic_echo";
  dds::Bus bus(b);
  Lines lines;
  const std::shared_ptr<void> reader =
      subscribe_any(bus, *t, observer_kind(t->kind), [&lines](const AnySample& m) {
        try {
          lines.push(m.json().dump());
        } catch (const std::exception& e) {  // not valid UTF-8 text, say
          lines.push(nlohmann::json{{"unprintable", e.what()}}.dump());
        }
      });
  long printed = 0;
  auto last = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(lines.mutex);
  while (count <= 0 || printed < count) {
    lines.arrived.wait_for(lock, std::chrono::milliseconds(50),
                           [&] { return !lines.queue.empty(); });
    while (!lines.queue.empty() && (count <= 0 || printed < count)) {
      const std::string line = std::move(lines.queue.front());
      lines.queue.pop_front();
      lock.unlock();
      out(line);
      ++printed;
      last = std::chrono::steady_clock::now();
      lock.lock();
    }
    if (stop && stop()) break;
    if (timeout_s > 0 &&
        std::chrono::steady_clock::now() - last > std::chrono::duration<double>(timeout_s))
      break;
  }
  return printed;
}

}  // namespace narrate::introspect
