#pragma once
// A thin layer over Fast DDS for the participants: one DomainParticipant per process, typed
// writers and readers with the QoS of their topic, and readers that queue samples so a
// lockstep participant can wait for the sample of a given tick while watching the writers'
// liveliness. Included only by participant sources (it pulls in Fast DDS).

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "narrate/dds/ros_names.hpp"
#include "narrate/dds/topic_kind.hpp"

namespace narrate::dds {

/// Where a run lives: domain id and partition keep concurrent runs apart.
struct BusOptions {
  int domain = 0;
  std::string partition = "narrate";
  std::string name = "narrate";  ///< participant name (shown by discovery tools)
  /// A writer that stops asserting liveliness for this long is taken as gone.
  double liveliness_lease_s = 0.45;  // within the 0.5 s a vanished peer must be noticed in
  /// Fault injection (tests): every writer of a Stream topic drops every Nth sample, as a lossy
  /// link would; 0: none.
  int drop_stream_every = 0;
  /// Told of every participant, writer and reader discovered in the domain (narrate topic
  /// list); must outlive the Bus.
  eprosima::fastdds::dds::DomainParticipantListener* discovery = nullptr;
};

/// Lost contact with the writers of a topic, or a wait that timed out.
class PeerLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A duration in seconds as a message gives it: "4 s", "0.25 s" (not "4.000000 s").
std::string seconds_text(double s);

/// One process's DomainParticipant with one publisher and one subscriber in the run's partition.
class Bus {
 public:
  explicit Bus(BusOptions options);
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  const BusOptions& options() const { return options_; }
  eprosima::fastdds::dds::DomainParticipant& participant() { return *participant_; }
  eprosima::fastdds::dds::Publisher& publisher() { return *publisher_; }
  eprosima::fastdds::dds::Subscriber& subscriber() { return *subscriber_; }
  /// The topic of ROS 2 name `name` ("/robot/state", "rt/robot/state" on the wire), created once
  /// per name, registering its type on first use.
  eprosima::fastdds::dds::Topic& topic(const std::string& name,
                                       eprosima::fastdds::dds::TypeSupport type);
  eprosima::fastdds::dds::DataWriterQos writer_qos(TopicKind kind) const;
  eprosima::fastdds::dds::DataReaderQos reader_qos(TopicKind kind) const;

 private:
  BusOptions options_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;  // owned by the factory
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::vector<eprosima::fastdds::dds::Topic*> topics_;
};

/// Counts the readers a writer has matched, for a wait on them (a handshake, not a sleep).
class ReaderWatch : public eprosima::fastdds::dds::DataWriterListener {
 public:
  /// Waits until at least `n` readers are matched; false after `timeout_s` without.
  bool wait_matched(int n, double timeout_s) const {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                             [&] { return matched_ >= n; });
  }

 private:
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& s) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      matched_ = s.current_count;
    }
    changed_.notify_all();
  }

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  int matched_ = 0;
};

/// A typed writer. `PubSub` is the fastddsgen PubSubType of `T`.
template <class T, class PubSub>
class Writer : public ReaderWatch {
 public:
  Writer(Bus& bus, const std::string& topic, TopicKind kind)
      : bus_(bus),
        stream_(kind == TopicKind::Stream),
        drop_every_(stream_ ? bus.options().drop_stream_every : 0) {
    auto& t =
        bus.topic(topic, eprosima::fastdds::dds::TypeSupport(std::make_unique<PubSub>().release()));
    writer_ = bus.publisher().create_datawriter(
        &t, bus.writer_qos(kind), this, eprosima::fastdds::dds::StatusMask::publication_matched());
    if (!writer_) throw std::runtime_error("DDS: cannot create a writer for " + topic);
  }
  ~Writer() override {
    if (writer_) {
      writer_->set_listener(nullptr);
      bus_.publisher().delete_datawriter(writer_);
    }
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  void write(T& sample) {
    if (drop_every_ > 0 && ++written_ % drop_every_ == 0) return;  // lost on the way
    bool ok = false;
    try {
      ok = writer_->write(&sample);
    } catch (const std::exception&) {
      // A reader that died holding a lock of its shared memory (boost::interprocess: "owner
      // died"): its sample is lost; the others got theirs, and the peers notice the dead one
      // through liveliness.
      return;
    }
    // A stream's sample may be lost on the way anyway (best effort; the waiting side asks
    // again). Fast DDS refused one right after a reader's process was killed (the simulator
    // then ended with "write failed"): the run goes on, and the peers notice the dead one
    // through liveliness.
    if (!ok && !stream_) throw std::runtime_error("DDS: write failed on " + topic());
  }
  /// Waits until every sample written so far was acknowledged by the matched readers.
  void flush(double timeout_s) {
    writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(timeout_s));
  }
  /// The topic it writes (its ROS 2 name).
  std::string topic() const { return ros_topic_name(writer_->get_topic()->get_name()); }
  /// Readers matched so far.
  int matched() const {
    eprosima::fastdds::dds::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return s.current_count;
  }

 private:
  Bus& bus_;
  bool stream_;
  int drop_every_;
  long long written_ = 0;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

/// Watches the writers of one reader: how many are matched, and whether they vanished.
class PeerWatch : public eprosima::fastdds::dds::DataReaderListener {
 public:
  /// Writers matched so far.
  int writers() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return writers_;
  }
  /// Empty while the writers are there; otherwise why they are taken as gone.
  std::string lost() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return lost_ ? lost_reason_ : std::string();
  }
  /// True when the writers left the domain cleanly (at the end of an episode, most often).
  bool left() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return left_;
  }
  /// Waits until at least `n` writers are matched; false after `timeout_s` without.
  bool wait_writers(int n, double timeout_s) const {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                             [&] { return writers_ >= n; });
  }
  /// Waits until the writers are taken as gone (lost() says why); false after `timeout_s`.
  bool wait_lost(double timeout_s) const {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return lost_; });
  }

 protected:
  /// A writer that died holding a lock of the shared memory the samples come through makes
  /// taking them throw (boost::interprocess: "owner died"): that writer is gone.
  void mark_lost(const std::string& why) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!lost_) lost_ = true, lost_reason_ = why;
    }
    changed_.notify_all();
  }
  static eprosima::fastdds::dds::StatusMask watched() {
    using eprosima::fastdds::dds::StatusMask;
    return StatusMask::subscription_matched() << StatusMask::liveliness_changed();
  }

 private:
  void on_subscription_matched(
      eprosima::fastdds::dds::DataReader*,
      const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      writers_ = s.current_count;
      if (s.current_count_change < 0 && s.current_count == 0) {
        left_ = true;
        if (!lost_) lost_ = true, lost_reason_ = "left the domain";
      }
    }
    changed_.notify_all();
  }
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& s) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (s.not_alive_count_change > 0) lost_ = true, lost_reason_ = "liveliness lost";
    }
    changed_.notify_all();
  }

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  int writers_ = 0;
  bool lost_ = false, left_ = false;
  std::string lost_reason_;
};

/// A typed reader whose samples are handed to a handler as they arrive, in the middleware's
/// thread (in the writer's when both are in one process): no wake-up of a second thread on the
/// way (the tracker's answer to every physics tick is one such hop). The handler must not block,
/// and must not throw.
template <class T, class PubSub>
class Subscription : public PeerWatch {
 public:
  Subscription(Bus& bus, const std::string& topic, TopicKind kind,
               std::function<void(const T&)> on_sample)
      : bus_(bus), name_(topic), on_sample_(std::move(on_sample)) {
    auto& t =
        bus.topic(topic, eprosima::fastdds::dds::TypeSupport(std::make_unique<PubSub>().release()));
    reader_ = bus.subscriber().create_datareader(
        &t, bus.reader_qos(kind), this,
        watched() << eprosima::fastdds::dds::StatusMask::data_available());
    if (!reader_) throw std::runtime_error("DDS: cannot create a reader for " + topic);
  }
  ~Subscription() override {
    if (reader_) {
      reader_->set_listener(nullptr);
      bus_.subscriber().delete_datareader(reader_);
    }
  }
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;
  /// The topic it reads.
  const std::string& topic() const { return name_; }

 private:
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    eprosima::fastdds::dds::SampleInfo info;
    try {
      while (r->take_next_sample(&sample_, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        if (info.valid_data) on_sample_(sample_);
    } catch (const std::exception& e) {  // thrown here it would end the process
      mark_lost(std::string("its shared memory failed: ") + e.what());
    }
  }

  Bus& bus_;
  std::string name_;
  std::function<void(const T&)> on_sample_;
  T sample_;  // only the middleware's thread touches it
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

/// A typed reader; waits notice writers that vanish. Samples are taken in the waiting thread
/// (no hand-over from the middleware's thread: one wake-up less per lockstep hop); only the
/// matched and liveliness statuses come through the listener.
template <class T, class PubSub>
class Reader : public PeerWatch {
 public:
  Reader(Bus& bus, const std::string& topic, TopicKind kind) : bus_(bus), name_(topic) {
    auto& t =
        bus.topic(topic, eprosima::fastdds::dds::TypeSupport(std::make_unique<PubSub>().release()));
    reader_ = bus.subscriber().create_datareader(&t, bus.reader_qos(kind), this, watched());
    if (!reader_) throw std::runtime_error("DDS: cannot create a reader for " + topic);
  }
  /// The topic it reads.
  const std::string& topic() const { return name_; }
  ~Reader() override {
    if (reader_) {
      reader_->set_listener(nullptr);
      bus_.subscriber().delete_datareader(reader_);
    }
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// True when a sample that `which` takes has arrived and is not yet taken.
  bool has(const std::function<bool(const T&)>& which) {
    drain();
    for (const T& m : queue_)
      if (which(m)) return true;
    return false;
  }
  /// The next sample, if one has arrived.
  std::optional<T> poll() {
    drain();
    if (queue_.empty()) return std::nullopt;
    T v = std::move(queue_.front());
    queue_.pop_front();
    return v;
  }
  /// Waits for the first sample that `accept` takes (older ones that `stale` says are past are
  /// dropped). Throws PeerLost when the writers vanish (`who` names them) or after `timeout_s`
  /// without it; `keep_going` is asked between slices (false: stop waiting, nullopt).
  std::optional<T> wait_for(const std::function<bool(const T&)>& accept,
                            const std::function<bool(const T&)>& stale, const std::string& who,
                            double timeout_s, const std::function<bool()>& keep_going = {}) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      drain();
      while (!queue_.empty() && stale && stale(queue_.front()) && !accept(queue_.front()))
        queue_.pop_front();
      for (auto it = queue_.begin(); it != queue_.end(); ++it)
        if (accept(*it)) {
          T v = std::move(*it);
          queue_.erase(it);
          return v;
        }
      if (const std::string why = lost(); !why.empty()) {
        // A peer that left cleanly most often saw the episode end: `keep_going` may learn so a
        // moment later (the news comes by another writer).
        const auto grace = std::chrono::steady_clock::now() + std::chrono::milliseconds(250);
        while (keep_going && left() && std::chrono::steady_clock::now() < grace) {
          if (!keep_going()) return std::nullopt;
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        if (keep_going && !keep_going()) return std::nullopt;
        throw PeerLost(who + " vanished (" + name_ + ": " + why + ")");
      }
      if (std::chrono::steady_clock::now() >= deadline)
        throw PeerLost(who + " sent nothing on " + name_ + " for " + seconds_text(timeout_s));
      if (keep_going && !keep_going()) return std::nullopt;
      reader_->wait_for_unread_message(eprosima::fastrtps::Duration_t(0.02));
    }
  }

 private:
  void drain() {
    T sample;
    eprosima::fastdds::dds::SampleInfo info;
    try {
      while (reader_->take_next_sample(&sample, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        if (info.valid_data) queue_.push_back(sample);
    } catch (const std::exception& e) {
      mark_lost(std::string("its shared memory failed: ") + e.what());
    }
  }
  Bus& bus_;
  std::string name_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::deque<T> queue_;  // only the owning thread touches it
};

}  // namespace narrate::dds
