// The camera participant: one camera's colour image, depth image and camera info, named as the
// RealSense ROS wrapper names them. The simulated camera renders the cell posed from the
// simulator's published state at its frame ticks (runner::SimCameras: forward kinematics, no
// physics), in lockstep; a recorded sequence or a V4L2 device plays in wall time.

#include <narrate_msgs/VisualizationPubSubTypes.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "camera_io.hpp"
#include "camera_source.hpp"
#include "convert.hpp"
#include "description.hpp"
#include "narrate/core/error.hpp"
#include "narrate/nodes/nodes.hpp"
#include "narrate/nodes/topics.hpp"
#include "narrate/perception/calibration.hpp"
#include "narrate/runner/episode_parts.hpp"
#include "narrate/runner/scene_perception.hpp"
#include "narrate/stop_signal/stop_signal.hpp"
#include "ready.hpp"
#include "scene_setup.hpp"
#include "viewer_msgs.hpp"
#include "waits.hpp"

namespace narrate::nodes {
namespace {

using dds::PeerLost;
using dds::TopicKind;
using namespace topic;

// The writers of one camera; a colour-only camera has no depth topic.
class CameraPort {
 public:
  CameraPort(dds::Bus& bus, const std::string& name, bool depth)
      : names_(camera_topics(name)),
        color_(bus, names_.color, TopicKind::Frames),
        info_(bus, names_.info, TopicKind::Frames) {
    if (depth) depth_ = std::make_unique<ImageWriter>(bus, names_.depth, TopicKind::Frames);
  }
  void publish(const perception::CameraFrame& f) {
    const auto h = header_of(f.stamp, names_.frame);
    auto color = to_msg(f.color, h);
    auto info = to_msg(f.info, h);
    // Depth and camera info first: a reader that has the colour image of a tick finds the rest.
    if (depth_) {
      auto depth = to_msg(f.depth, h);
      depth_->write(depth);
    }
    info_.write(info);
    color_.write(color);
  }
  /// The topics it writes (told on /episode/ready).
  std::vector<std::string> topics() const {
    std::vector<std::string> t{names_.color, names_.info};
    if (depth_) t.push_back(names_.depth);
    return t;
  }
  /// A reader on every topic it writes, or which lack one.
  Lacking lacking() const {
    Lacking l;
    l.readers_of(color_, 1).readers_of(info_, 1);
    if (depth_) l.readers_of(*depth_, 1);
    return l;
  }
  void flush(double timeout_s) {
    if (depth_) depth_->flush(timeout_s);
    info_.flush(timeout_s);
    color_.flush(timeout_s);
  }

 private:
  CameraTopics names_;
  ImageWriter color_;
  InfoWriter info_;
  std::unique_ptr<ImageWriter> depth_;
};

// The camera's optical frame in the world as its calibration gives it, latched on /tf_static
// for viewers (its images name that frame); it lives as long as the run.
class OpticalFrame {
 public:
  OpticalFrame(dds::Bus& bus, const std::string& camera, const std::string& calibration)
      : writer_(bus, kTfStatic, TopicKind::Latched) {
    const std::string where = camera_topics(camera).calibration;
    const perception::CameraCalibration c = perception::parse_calibration(calibration, where);
    geometry_msgs::msg::TransformStamped f;
    f.header(header_of(0.0, kWorldFrame));
    f.child_frame_id(camera_topics(camera).frame);
    f.transform(to_transform(c.world_from_camera));
    tf2_msgs::msg::TFMessage m;
    m.transforms().push_back(f);
    writer_.write(m);
  }

 private:
  dds::Writer<tf2_msgs::msg::TFMessage, tf2_msgs::msg::TFMessagePubSubType> writer_;
};

// Physics ticks between frames of the simulated camera: 1 / rate must be a whole number of MPC
// periods (the perception participant estimates at MPC ticks).
int frame_ticks(const CameraOptions& c, const Setup& s) {
  const double period = 1.0 / c.rate_hz;
  const double mpc_periods = period / s.mpc.dt;
  if (std::abs(mpc_periods - std::round(mpc_periods)) > 1e-9 || std::round(mpc_periods) < 1.0)
    throw InputError("--rate " + std::to_string(c.rate_hz) +
                     ": 1 / rate = " + std::to_string(period) +
                     " s is not a multiple of the MPC period " + std::to_string(s.mpc.dt) + " s");
  return static_cast<int>(std::lround(period / s.tick));
}

// The camera's calibration as it latches it on /camera/NAME/calibration: its --calibration
// file, else (a simulated camera) from the board on the simulated table, before the episode;
// none for a real camera without a file (perception then needs its own).
std::optional<std::string> calibration_of(const runner::RunOptions& o, const CameraOptions& c,
                                          const sim::SceneSpec* scene) {
  const auto files = runner::calibration_files(o.perception.calibration_files);
  if (const auto f = files.find(c.name); f != files.end()) return f->second.text;
  if (!scene) {
    spdlog::warn("camera {}: no --calibration file: it publishes no {}", c.name,
                 camera_topics(c.name).calibration);
    return std::nullopt;
  }
  return runner::sim_camera_calibration_yaml(*scene, c.name, o.seed);
}

// The simulated camera, in lockstep: at each frame tick the state and the truth of that tick in,
// the frame out.
int run_sim_camera(const runner::RunOptions& o, const NodeOptions& n, const CameraOptions& c) {
  // The simulated camera stands in for the cell's: it renders the scene the simulator builds.
  const sim::SceneSpec scene = scene_of(o);
  const Setup s = setup_of(runner::cell_description(scene), o);
  const int every = frame_ticks(c, s);
  const runner::SimCameras cameras(scene, {c.name}, o.seed, 1.0 / c.rate_hz);
  const std::optional<std::string> calibration = calibration_of(o, c, &scene);
  dds::Bus bus(bus_options(n, "camera_" + c.name));
  const LatchedText calibrated(bus, camera_topics(c.name).calibration, *calibration);
  const OpticalFrame optical(bus, c.name, *calibration);
  StatesReader states(bus, kStatesMpc, TopicKind::Lockstep);
  ScenesReader truth(bus, kScene, TopicKind::Lockstep);
  StatusReader verdicts(bus, kVerdict, TopicKind::Events);
  CameraPort port(bus, c.name, true);
  ReadyWriter ready(bus, kReady, TopicKind::Events);
  KeepWaiting go(verdicts);
  const std::string who = "camera " + c.name;
  try {
    wait_for_peers([&] { return Lacking().writers_of(states, 1).writers_of(truth, 1); },
                   n.join_timeout_s, "simulator");
    announce_ready(ready, who, {}, port.topics());
    for (unsigned long long k = 0;; k += static_cast<unsigned long long>(every)) {
      const auto st = states.wait_for(at_tick<narrate_msgs::msg::RobotStates>(k),
                                      before_tick<narrate_msgs::msg::RobotStates>(k),
                                      "the simulator", n.wait_timeout_s, go);
      if (!st) break;
      const auto sc = truth.wait_for(at_tick<narrate_msgs::msg::SceneSample>(k),
                                     before_tick<narrate_msgs::msg::SceneSample>(k),
                                     "the simulator", n.wait_timeout_s, go);
      if (!sc) break;
      const auto frames = cameras.capture(st->t(), from_msg(*st, s.names, s.dofs), from_msg(*sc));
      port.publish(frames.front());
    }
  } catch (const PeerLost& e) {
    spdlog::error("{}: {}", who, e.what());
    return kNodeVanished;
  }
  return kNodeOk;
}

// A recorded sequence or a device, at `rate` frames per wall second once a reader is there;
// stamps are wall seconds since the first frame.
int play(const runner::RunOptions& o, const NodeOptions& n, const CameraOptions& c,
         FrameSource& source) {
  const std::optional<std::string> calibration = calibration_of(o, c, nullptr);
  dds::Bus bus(bus_options(n, "camera_" + c.name));
  std::optional<LatchedText> calibrated;
  std::optional<OpticalFrame> optical;
  if (calibration) {
    calibrated.emplace(bus, camera_topics(c.name).calibration, *calibration);
    optical.emplace(bus, c.name, *calibration);
  }
  CameraPort port(bus, c.name, source.has_depth());
  ReadyWriter ready(bus, kReady, TopicKind::Events);
  const std::string who = "camera " + c.name;
  try {
    wait_for_peers([&] { return port.lacking(); }, n.join_timeout_s,
                   "reader of " + camera_topics(c.name).color);
  } catch (const PeerLost& e) {
    spdlog::error("{}: {}", who, e.what());
    return kNodeVanished;
  }
  announce_ready(ready, who, {}, port.topics());
  const StopSignal& stop = StopSignal::install();
  const double period = 1.0 / c.rate_hz;
  for (long i = 0;; ++i) {
    auto f = source.next();
    if (!f) break;
    f->camera = c.name;
    f->stamp = static_cast<double>(i) * period;
    port.publish(*f);
    if (stop.wait_for(period)) break;  // pacing at the rate, or a stop
  }
  port.flush(5.0);  // the last frames reach the readers before this participant leaves
  return kNodeOk;
}

}  // namespace

int run_camera_node(const runner::RunOptions& options, const NodeOptions& node,
                    const CameraOptions& camera) {
  StopSignal::install().clear();
  if (!(camera.rate_hz > 0.0) || !std::isfinite(camera.rate_hz))
    throw InputError("--rate: must be > 0 frames per second, found " +
                     std::to_string(camera.rate_hz));
  if (camera.source == "sim") return run_sim_camera(options, node, camera);
  std::unique_ptr<FrameSource> source;
  if (camera.source.rfind("dir:", 0) == 0) {
    source = recorded_frames(camera.source.substr(4), camera.name);
  } else if (camera.source.rfind("v4l2:", 0) == 0) {
    if (camera.camera_info.empty())
      throw InputError("--source " + camera.source +
                       " needs --camera-info CI.json (a real camera's intrinsics are not guessed)");
    const auto info =
        perception::parse_camera_info_json(read_text_file(camera.camera_info), camera.camera_info);
    source = v4l2_frames(camera.source.substr(5), info, camera.name);
  } else {
    throw InputError("--source \"" + camera.source +
                     "\": expected sim, v4l2:/dev/videoN or dir:PATH");
  }
  return play(options, node, camera, *source);
}

// ---- a recorded sequence ---------------------------------------------------------------------

namespace {

class RecordedFrames final : public FrameSource {
 public:
  RecordedFrames(const std::string& dir, const std::string& camera) : camera_(camera) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw InputError("dir:" + dir + ": not a directory");
    const std::string info_path = (fs::path(dir) / "camera_info.json").string();
    info_ = perception::parse_camera_info_json(read_text_file(info_path), info_path);
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      const std::string suffix = "_color.png";
      if (name.size() != 6 + suffix.size() || name.compare(6, suffix.size(), suffix) != 0 ||
          !std::all_of(name.begin(), name.begin() + 6,
                       [](char ch) { return ch >= '0' && ch <= '9'; }))
        continue;
      const std::string depth = (fs::path(dir) / (name.substr(0, 6) + "_depth.png")).string();
      if (!fs::exists(depth))
        throw InputError(depth + ": missing (every NNNNNN_color.png has its NNNNNN_depth.png)");
      frames_.push_back({e.path().string(), depth});
    }
    if (frames_.empty()) throw InputError("dir:" + dir + ": no NNNNNN_color.png frames");
    std::sort(frames_.begin(), frames_.end());
  }
  std::optional<perception::CameraFrame> next() override {
    if (next_ == frames_.size()) return std::nullopt;
    const auto& [color, depth] = frames_[next_++];
    perception::CameraFrame f;
    f.camera = camera_;
    f.info = info_;
    f.color = perception::read_color_image(color);
    f.depth = perception::read_depth_image(depth);
    return f;
  }
  bool has_depth() const override { return true; }

 private:
  std::string camera_;
  perception::CameraInfo info_;
  std::vector<std::pair<std::string, std::string>> frames_;  // colour, depth paths
  std::size_t next_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> recorded_frames(const std::string& dir, const std::string& camera) {
  return std::make_unique<RecordedFrames>(dir, camera);
}

}  // namespace narrate::nodes
