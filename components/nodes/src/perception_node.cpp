// The perception participant: every camera's frames in, the scene estimate out. At every MPC
// tick it reads the arms' state of that tick; at a frame tick it first waits for every camera's
// frame of that tick and takes them (runner::ScenePerception, the block the one-process run
// uses, in the same order: frames, then objects), then publishes /scene/estimated. It never
// reads the simulator's truth. A camera that vanished, or sent no frame of a frame tick within
// the wait, is left out of that tick: the estimates age and go stale, and the executive holds.

#include <narrate_msgs/VisualizationPubSubTypes.h>
#include <spdlog/spdlog.h>

#include <map>
#include <optional>
#include <set>

#include "camera_io.hpp"
#include "convert.hpp"
#include "description.hpp"
#include "narrate/core/error.hpp"
#include "narrate/nodes/nodes.hpp"
#include "narrate/nodes/topics.hpp"
#include "narrate/perception/cell_json.hpp"
#include "narrate/runner/perception_block.hpp"
#include "narrate/runner/verdict.hpp"
#include "narrate/stop_signal/stop_signal.hpp"
#include "ready.hpp"
#include "viewer_msgs.hpp"
#include "waits.hpp"

namespace narrate::nodes {
namespace {

using dds::PeerLost;
using dds::TopicKind;
using namespace topic;

// One camera's readers and what is known of it.
struct CameraInputs {
  std::string name;
  CameraTopics topics;
  ImageReader color, depth;
  InfoReader info;
  bool has_depth = false;  // as its announcement on /episode/ready says
  bool gone = false;       // vanished: left out of every frame tick from then on
  CameraInputs(dds::Bus& bus, const std::string& camera)
      : name(camera),
        topics(camera_topics(camera)),
        color(bus, topics.color, TopicKind::Frames),
        depth(bus, topics.depth, TopicKind::Frames),
        info(bus, topics.info, TopicKind::Frames) {}
  std::string who() const { return "camera " + name; }
  void lacking(Lacking& l) const {
    l.writers_of(color, 1).writers_of(info, 1);
    if (has_depth) l.writers_of(depth, 1);
  }
};

// The participant's readers and writers.
struct PerceptionTopics {
  StatesReader states;
  StatusReader verdicts, ready_in;
  std::vector<std::unique_ptr<CameraInputs>> cameras;
  dds::Writer<narrate_msgs::msg::SceneSample, narrate_msgs::msg::SceneSamplePubSubType> estimated;
  StatusWriter status;
  MarkersWriter markers;
  CloudWriter points;
  ReadyWriter ready;
  // The estimate's frames (estimated/NAME) for viewers; no one waits for them.
  dds::Writer<tf2_msgs::msg::TFMessage, tf2_msgs::msg::TFMessagePubSubType> tf;
  PerceptionTopics(dds::Bus& bus, const std::vector<std::string>& names)
      : states(bus, kStatesMpc, TopicKind::Lockstep),
        verdicts(bus, kVerdict, TopicKind::Events),
        ready_in(bus, kReady, TopicKind::Events),
        estimated(bus, kEstimated, TopicKind::Lockstep),
        status(bus, kPerceptionStatus, TopicKind::Events),
        markers(bus, kMarkers, TopicKind::Frames),
        points(bus, kPoints, TopicKind::Frames),
        ready(bus, kReady, TopicKind::Events),
        tf(bus, kTf, TopicKind::Latched) {
    for (const auto& n : names) cameras.push_back(std::make_unique<CameraInputs>(bus, n));
  }
  // Every camera announced itself (which tells whether it has depth) and every topic matched.
  Lacking lacking() {
    while (auto r = ready_in.poll())
      for (auto& c : cameras)
        if (r->source() == c->who()) {
          announced_.insert(c->name);
          for (const auto& t : r->writes()) c->has_depth |= t == c->topics.depth;
        }
    Lacking l;
    for (auto& c : cameras) {
      l.need(c->who() + " ready", announced_.count(c->name) > 0);
      c->lacking(l);
    }
    return l.writers_of(states, 1).readers_of(estimated, 1);
  }

 private:
  std::set<std::string> announced_;
};

class PerceptionLoop {
 public:
  PerceptionLoop(const Setup& s, runner::ScenePerception& perception, PerceptionTopics& io,
                 double timeout_s)
      : s_(s), perception_(perception), io_(io), timeout_(timeout_s), go_(io.verdicts) {}

  int run() {
    for (unsigned long long k = 0;; k += static_cast<unsigned long long>(s_.every)) {
      const auto st = io_.states.wait_for(at_tick<narrate_msgs::msg::RobotStates>(k),
                                          before_tick<narrate_msgs::msg::RobotStates>(k),
                                          "the simulator", timeout_, go_);
      if (!st) return kNodeOk;
      const double t = st->t();
      const auto arms = from_msg(*st, s_.names, s_.dofs);
      if (perception_.frame_due(t)) {
        std::vector<perception::CameraFrame> frames;
        if (!collect(k, t, frames)) return kNodeOk;
        perception_.take_frames(t, arms, frames);
        publish_inspection(k, t);
      }
      report(k, t);
      const std::vector<ObjectState> estimate = perception_.objects(t, arms);
      auto out = to_msg(k, estimate, true);
      io_.estimated.write(out);
      auto frames = object_frames(t, estimate, "estimated/");
      io_.tf.write(frames);
    }
  }

 private:
  // Every live camera's frame of tick k (stamped t); false: told to stop.
  bool collect(unsigned long long k, double t, std::vector<perception::CameraFrame>& frames) {
    using sensor_msgs::msg::CameraInfo;
    using sensor_msgs::msg::Image;
    for (auto& c : io_.cameras) {
      if (c->gone) continue;
      try {
        bool overtaken = false;
        const auto color = part_of<Image>(c->color, k, c->who(), overtaken);
        const auto info =
            color ? part_of<CameraInfo>(c->info, k, c->who(), overtaken) : std::nullopt;
        std::optional<Image> depth;
        if (info && c->has_depth) depth = part_of<Image>(c->depth, k, c->who(), overtaken);
        if (overtaken) {
          left_out(*c, t);
          continue;
        }
        if (!color || !info || (c->has_depth && !depth)) return false;
        frames.push_back(frame_from_msgs(c->name, t, *color, depth ? &*depth : nullptr, *info));
      } catch (const PeerLost& e) {
        c->gone = !c->color.lost().empty();
        spdlog::warn("perception: t={:.2f} s: {}; its frame is left out{}", t, e.what(),
                     c->gone ? " from now on" : "");
      } catch (const InputError& e) {
        ++rejected_;
        spdlog::warn("perception: t={:.2f} s: frame refused ({} so far): {}", t, rejected_,
                     e.what());
      }
    }
    return true;
  }

  // camera_sample with this loop's tick, timeout and keep-going test.
  template <class Msg, class R>
  std::optional<Msg> part_of(R& reader, unsigned long long k, const std::string& who,
                             bool& overtaken) {
    return camera_sample<Msg>(reader, k, s_.tick, who, timeout_, go_, overtaken);
  }

  // Said the first time and every 100th.
  void left_out(const CameraInputs& c, double t) {
    if (overtaken_++ % 100 != 0) return;
    spdlog::warn(
        "perception: t={:.2f} s: {}'s frame was overtaken by a later one before it was read "
        "(perception is behind the robot's clock); left out ({} so far)",
        t, c.who(), overtaken_);
  }

  // The figures so far, for the simulator's verdict (it scores the estimate against the truth
  // itself): written before the estimate of the same tick.
  void report(unsigned long long k, double t) {
    runner::PerceptionFigures f = perception_.figures();
    f.rejected_frames += rejected_;
    f.overtaken_frames = overtaken_;
    narrate_msgs::msg::EpisodeStatus s;
    s.source("perception");
    s.tick(k);
    s.t(t);
    s.verdict_json(runner::perception_json(f).dump());
    io_.status.write(s);
  }

  void publish_inspection(unsigned long long k, double t) {
    const auto h = header_of(t, "world");
    auto m = markers_to_msg(k, perception_.observations(), h);
    io_.markers.write(m);
    auto p = points_to_msg(perception_.observations(), h);
    io_.points.write(p);
  }

  const Setup& s_;
  runner::ScenePerception& perception_;
  PerceptionTopics& io_;
  double timeout_;
  KeepWaiting go_;
  long rejected_ = 0;   // frames refused at conversion (validation's are the estimator's)
  long overtaken_ = 0;  // frames a later one overtook before they were read
};

// What the files give of the block's setup (--cell, --calibration), read before anything is
// awaited: a bad file is refused at once.
struct SetupFiles {
  std::optional<perception::PerceptionCell> cell;
  std::map<std::string, runner::CalibrationFile> calibrations;  // by camera
};

SetupFiles setup_files(const runner::PerceptionOptions& o) {
  SetupFiles f;
  if (!o.cell_file.empty()) f.cell = perception::read_perception_cell(o.cell_file);
  f.calibrations = runner::calibration_files(o.calibration_files);
  return f;
}

// The block's setup as the cell gives it: the robot as it described itself, what to look for
// (--cell's file, else the simulator's /perception/cell) and each camera's calibration (its
// --calibration file, else what the camera latches on /camera/NAME/calibration), in the
// cameras' order.
runner::PerceptionSetup await_perception_setup(dds::Bus& bus, const runner::PerceptionOptions& o,
                                               SetupFiles files, const Setup& s, double timeout_s) {
  runner::PerceptionSetup p;
  p.robot = s.cell;
  if (files.cell)
    p.cell = std::move(*files.cell);
  else
    await_text(bus, kPerceptionCell, "perception cell", "the simulator", timeout_s, "perception",
               [&](const std::string& text) {
                 p.cell = perception::parse_perception_cell(text, kPerceptionCell);
               });
  for (const auto& camera : o.cameras) {
    if (const auto f = files.calibrations.find(camera); f != files.calibrations.end()) {
      p.calibrations.push_back(std::move(f->second.calibration));
      continue;
    }
    const std::string topic = camera_topics(camera).calibration;
    await_text(
        bus, topic, "calibration", "camera " + camera, timeout_s, "perception",
        [&](const std::string& text) {
          perception::CameraCalibration c = perception::parse_calibration(text, topic);
          if (c.camera != camera)
            throw InputError("the calibration of camera '" + c.camera + "', not '" + camera + "'");
          p.calibrations.push_back(std::move(c));
        });
  }
  return p;
}

}  // namespace

int run_perception_node(const runner::RunOptions& options, const NodeOptions& node) {
  StopSignal::install().clear();
  SetupFiles files = setup_files(options.perception);
  dds::Bus bus(bus_options(node, "perception"));
  const Setup s = await_setup(bus, options, node.join_timeout_s, "perception");
  // Its topics first, so the language participant sees its reader; the simulator does not start
  // before the announcement below, which comes once the block is set up.
  PerceptionTopics io(bus, options.perception.cameras);
  std::vector<std::string> awaits;
  for (const auto& c : io.cameras) awaits.push_back(c->who());
  try {
    wait_for_peers([&] { return io.lacking(); }, node.join_timeout_s,
                   "simulator, cameras and a reader of " + std::string(kEstimated));
    // The cameras are up: what they latch (their calibrations) is there by now.
    runner::ScenePerception perception(
        await_perception_setup(bus, options.perception, std::move(files), s, node.join_timeout_s),
        s.arms, options.perception, s.tick);
    announce_ready(io.ready, "perception", awaits, {kEstimated, kMarkers, kPoints});
    return PerceptionLoop(s, perception, io, node.wait_timeout_s).run();
  } catch (const PeerLost& e) {
    spdlog::error("perception: {}", e.what());
    return kNodeVanished;
  }
}

}  // namespace narrate::nodes
