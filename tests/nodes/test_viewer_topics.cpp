// The topics ROS 2 viewers expect (/joint_states, /tf, /tf_static, /scene/markers), read by a
// participant of the test's own during a multi-process run: named as the /robot_description
// URDF names its joints and links, equal to the robot side's state, the tool frames to forward
// kinematics, the markers to the objects, the plans and the formulation's keep-out spheres.

#include <gtest/gtest.h>
#include <narrate_msgs/CellPubSubTypes.h>
#include <narrate_msgs/EpisodePubSubTypes.h>
#include <narrate_msgs/SensorPubSubTypes.h>
#include <narrate_msgs/StandardPubSubTypes.h>
#include <narrate_msgs/TrajectoryPubSubTypes.h>
#include <narrate_msgs/VisualizationPubSubTypes.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <future>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include "cell_convert.hpp"
#include "cli/run_cli.hpp"
#include "convert.hpp"
#include "narrate/dds/bus.hpp"
#include "narrate/episode/cell.hpp"
#include "narrate/perception/calibration.hpp"
#include "narrate/sim/robot_description.hpp"
#include "ros_time.hpp"
#include "viewer_msgs.hpp"

namespace narrate {
namespace {

using dds::TopicKind;
using narrate_msgs::msg::RobotStates;
using narrate_msgs::msg::SceneSample;
using narrate_msgs::msg::Trajectory;
using sensor_msgs::msg::JointState;
using tf2_msgs::msg::TFMessage;
using visualization_msgs::msg::Marker;
using visualization_msgs::msg::MarkerArray;
namespace kind = visualization_msgs::msg::Marker_Constants;

// Every sample of one topic that came, in the order it came (the middleware's thread adds).
template <class T, class PubSub>
class Collected {
 public:
  Collected(dds::Bus& bus, const std::string& topic, TopicKind kind)
      : sub_(bus, topic, kind, [this](const T& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          samples_.push_back(m);
        }) {}
  /// Waits until `n` writers are matched (the handshake before the samples count).
  bool matched(int n, double timeout_s) const { return sub_.wait_writers(n, timeout_s); }
  std::vector<T> samples() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<T> samples_;
  dds::Subscription<T, PubSub> sub_;
};

// What a run showed on the viewer topics and what they are checked against.
struct Watched {
  int code = -1;
  std::string err;
  bool matched = false;  // every reader saw its writers while the run went
  episode::CellDescription cell;
  std::string urdf;
  std::vector<JointState> joints;
  std::vector<TFMessage> tf, tf_static;
  std::vector<MarkerArray> markers;
  std::vector<RobotStates> states;  // /robot/state/mpc_tick
  std::vector<SceneSample> scenes, estimates;
  std::vector<Trajectory> trajectories;
  std::map<std::string, std::string> calibrations;  // by camera: its latched YAML
};

// The latched sample of `topic` (written by `who`), or nullopt after 60 s.
template <class T, class PubSub>
std::optional<T> latched(dds::Bus& bus, const std::string& topic, const std::string& who) {
  dds::Reader<T, PubSub> r(bus, topic, TopicKind::Latched);
  return r.wait_for([](const T&) { return true; }, {}, who, 60.0);
}

// A launch file of the four participants of `task` whose simulator runs at wall-clock speed for
// `seconds` of sim time (long enough after the handshake to see hundreds of samples).
std::string four_participants(const std::string& task, int seconds) {
  std::ostringstream f;
  f << "nodes:\n  - {name: sim, node: sim, episode: true, args: [--task, " << task
    << ", --real-time, --time-limit, '" << seconds << "']}\n"
    << "  - {name: language, node: language, args: [--task, " << task << "]}\n"
    << "  - {name: mpc, node: mpc, args: [--task, " << task << "]}\n"
    << "  - {name: tracker, node: tracker, args: [--task, " << task << "]}\n";
  return f.str();
}

// Runs the participants of launch file text `nodes` in a partition of its own, watching.
// `cameras`: whose latched calibrations to keep.
Watched watch(const std::string& what, const std::string& nodes,
              const std::vector<std::string>& cameras = {}) {
  const std::string partition = "test-viewers-" + what + "-" + std::to_string(getpid());
  const std::string file = ::testing::TempDir() + partition + ".yaml";
  std::ofstream(file) << nodes;
  dds::BusOptions b;
  b.partition = partition;
  b.name = "test_viewers";
  dds::Bus bus(b);
  Collected<JointState, sensor_msgs::msg::JointStatePubSubType> joints(bus, "/joint_states",
                                                                       TopicKind::Sampled);
  Collected<TFMessage, tf2_msgs::msg::TFMessagePubSubType> tf(bus, "/tf", TopicKind::Latched);
  Collected<TFMessage, tf2_msgs::msg::TFMessagePubSubType> tf_static(bus, "/tf_static",
                                                                     TopicKind::Latched);
  Collected<MarkerArray, visualization_msgs::msg::MarkerArrayPubSubType> markers(
      bus, "/scene/markers", TopicKind::Latched);
  Collected<RobotStates, narrate_msgs::msg::RobotStatesPubSubType> states(
      bus, "/robot/state/mpc_tick", TopicKind::Lockstep);
  Collected<SceneSample, narrate_msgs::msg::SceneSamplePubSubType> scenes(
      bus, "/scene/ground_truth", TopicKind::Lockstep);
  Collected<SceneSample, narrate_msgs::msg::SceneSamplePubSubType> estimates(
      bus, "/scene/estimated", TopicKind::Lockstep);
  Collected<Trajectory, narrate_msgs::msg::TrajectoryPubSubType> trajectories(
      bus, "/mpc/trajectory", TopicKind::Lockstep);
  auto run = std::async(std::launch::async, [&] {
    return testing::run_narrate("launch " + file + " --seed 2 --json --partition " + partition);
  });
  Watched w;
  w.matched = joints.matched(1, 60.0) && tf.matched(1, 60.0) && tf_static.matched(1, 60.0) &&
              markers.matched(2, 60.0);  // language and mpc
  const auto cell =
      latched<narrate_msgs::msg::CellDescription, narrate_msgs::msg::CellDescriptionPubSubType>(
          bus, "/robot/cell", "the robot side");
  const auto urdf = latched<std_msgs::msg::String, std_msgs::msg::StringPubSubType>(
      bus, "/robot_description", "the robot side");
  for (const std::string& c : cameras)
    if (const auto text = latched<std_msgs::msg::String, std_msgs::msg::StringPubSubType>(
            bus, "/camera/" + c + "/calibration", "camera " + c))
      w.calibrations[c] = text->data();
  const testing::CliRun r = run.get();
  std::remove(file.c_str());
  w.code = r.code;
  w.err = r.err;
  if (cell) w.cell = nodes::from_msg(*cell);
  if (urdf) w.urdf = urdf->data();
  w.joints = joints.samples();
  w.tf = tf.samples();
  w.tf_static = tf_static.samples();
  w.markers = markers.samples();
  w.states = states.samples();
  w.scenes = scenes.samples();
  w.estimates = estimates.samples();
  w.trajectories = trajectories.samples();
  return w;
}

bool same_stamp(const builtin_interfaces::msg::Time& a, const builtin_interfaces::msg::Time& b) {
  return a.sec() == b.sec() && a.nanosec() == b.nanosec();
}

// The sample of `all` stamped `t` (by sim seconds), or null.
template <class T, class StampOf>
const T* at_stamp(const std::vector<T>& all, const builtin_interfaces::msg::Time& t,
                  StampOf stamp_of) {
  for (const T& s : all)
    if (same_stamp(stamp_of(s), t)) return &s;
  return nullptr;
}

const RobotStates* state_at(const Watched& w, const builtin_interfaces::msg::Time& t) {
  return at_stamp(w.states, t, [](const RobotStates& s) { return nodes::to_time(s.t()); });
}

unsigned long long tick_of(const Watched& w, const builtin_interfaces::msg::Time& t) {
  return static_cast<unsigned long long>(std::llround(nodes::from_time(t) / w.cell.control_period));
}

// The ground truth of the MPC tick stamped `t`, or null.
const SceneSample* scene_at(const Watched& w, const builtin_interfaces::msg::Time& t) {
  const unsigned long long k = tick_of(w, t);
  for (const SceneSample& s : w.scenes)
    if (s.tick() == k) return &s;
  return nullptr;
}

std::string prefix_of(const episode::ArmDescription& a) {
  return a.name.empty() ? "" : a.name + "_";
}

// The arms' measured state of a sample, as the cell describes them.
std::vector<episode::ArmInput> inputs_of(const Watched& w, const RobotStates& s) {
  std::vector<std::string> names;
  std::vector<int> dofs;
  for (const auto& a : w.cell.arms) {
    names.push_back(a.name);
    dofs.push_back(static_cast<int>(a.joints.size()));
  }
  return nodes::from_msg(s, names, dofs);
}

// A frame's parent and its pose in it.
struct Edge {
  std::string parent;
  Eigen::Isometry3d pose;
};

void add_edges(const TFMessage& m, std::map<std::string, Edge>& edges) {
  for (const auto& f : m.transforms())
    edges[f.child_frame_id()] = {f.header().frame_id(), nodes::from_transform(f.transform())};
}

// The world pose of `frame` through `edges`; nullopt when its chain does not reach the world.
std::optional<Eigen::Isometry3d> world_pose(std::string frame,
                                            const std::map<std::string, Edge>& edges) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int depth = 0; depth < 64 && frame != "world"; ++depth) {
    const auto e = edges.find(frame);
    if (e == edges.end()) return std::nullopt;
    pose = e->second.pose * pose;
    frame = e->second.parent;
  }
  if (frame != "world") return std::nullopt;
  return pose;
}

bool has_child(const TFMessage& m, const std::string& child) {
  return std::any_of(m.transforms().begin(), m.transforms().end(),
                     [&](const auto& f) { return f.child_frame_id() == child; });
}

// The /tf samples of the arms' links (not the objects').
std::vector<const TFMessage*> link_samples(const Watched& w, const std::string& a_link) {
  std::vector<const TFMessage*> out;
  for (const TFMessage& m : w.tf)
    if (has_child(m, a_link)) out.push_back(&m);
  return out;
}

// /tf_static as a viewer holds it: every writer's latest sample together.
std::map<std::string, Edge> static_edges(const Watched& w) {
  std::map<std::string, Edge> edges;
  for (const TFMessage& m : w.tf_static) add_edges(m, edges);
  return edges;
}

// The checks every cell's run passes: joint names and positions, the arms' bases on
// /tf_static, every link on /tf, the tool frames against forward kinematics.
void check_robot_side(const Watched& w) {
  ASSERT_TRUE(w.matched) << w.err;
  ASSERT_FALSE(w.cell.arms.empty()) << w.err;
  const sim::RobotDescription d = sim::parse_urdf(w.urdf, ".", "/robot_description");
  std::set<std::string> moving, links;
  for (const auto& j : d.joints)
    if (j.movable()) moving.insert(j.name);
  for (const auto& l : d.links) links.insert(l.name);

  // /joint_states: the URDF's moving joints, each at its /robot/state value of the same tick.
  ASSERT_GT(w.joints.size(), 100u) << "100 Hz for seconds after the handshake";
  int compared = 0;
  for (const JointState& js : w.joints) {
    ASSERT_EQ(std::set<std::string>(js.name().begin(), js.name().end()), moving);
    ASSERT_EQ(js.position().size(), js.name().size());
    const RobotStates* st = state_at(w, js.header().stamp());
    if (!st) continue;
    const auto in = inputs_of(w, *st);
    std::map<std::string, double> expected;
    for (std::size_t a = 0; a < w.cell.arms.size(); ++a) {
      const auto& arm = w.cell.arms[a];
      for (std::size_t i = 0; i < arm.joints.size(); ++i)
        expected[prefix_of(arm) + arm.joints[i].name] = in[a].q[static_cast<long>(i)];
      for (const auto& f : arm.finger_joints)
        expected[prefix_of(arm) + f] = in[a].gripper_width / 2.0;
    }
    for (std::size_t i = 0; i < js.name().size(); ++i)
      ASSERT_EQ(js.position()[i], expected.at(js.name()[i])) << js.name()[i];
    ++compared;
  }
  EXPECT_GT(compared, 10) << "MPC ticks whose state both topics carried";

  // /tf_static: world -> each arm's base at the cell's base pose.
  const std::map<std::string, Edge> fixed = static_edges(w);
  for (const auto& arm : w.cell.arms) {
    const auto base = fixed.find(prefix_of(arm) + arm.base_link);
    ASSERT_NE(base, fixed.end()) << prefix_of(arm) + arm.base_link;
    EXPECT_EQ(base->second.parent, "world");
    EXPECT_LT((base->second.pose.translation() - arm.base_position).norm(), 1e-12);
    EXPECT_LT((base->second.pose.linear() - arm.world_from_base().linear()).norm(), 1e-12);
  }

  // /tf: every link but the world's and the bases' (on /tf_static), each tool frame where
  // forward kinematics of the cell's arm model puts it.
  const auto arms = episode::arm_setups(w.cell);
  const auto& first = w.cell.arms[0];
  const auto samples = link_samples(w, prefix_of(first) + first.tool_link);
  ASSERT_GT(samples.size(), 100u);
  int posed = 0;
  for (const TFMessage* m : samples) {
    std::set<std::string> framed;
    for (const auto& f : m->transforms()) framed.insert(f.child_frame_id());
    for (const auto& [child, e] : fixed) framed.insert(child);
    framed.insert("world");
    for (const auto& l : links) ASSERT_TRUE(framed.count(l)) << "no frame of link " << l;
    const RobotStates* st = state_at(w, m->transforms()[0].header().stamp());
    if (!st) continue;
    std::map<std::string, Edge> edges = fixed;
    add_edges(*m, edges);
    const auto in = inputs_of(w, *st);
    for (std::size_t a = 0; a < arms.size(); ++a) {
      const auto tcp = world_pose(prefix_of(w.cell.arms[a]) + w.cell.arms[a].tool_link, edges);
      ASSERT_TRUE(tcp);
      const Eigen::Isometry3d fk = arms[a].model.forward(in[a].q);
      EXPECT_LT((tcp->translation() - fk.translation()).norm(), 1e-9);
      EXPECT_LT((tcp->linear() - fk.linear()).norm(), 1e-9);
    }
    ++posed;
  }
  EXPECT_GT(posed, 10);
}

TEST(ViewerTopics, TheRobotSidesJointsAndFramesAreItsUrdfsAtItsState) {
  const Watched w = watch("stack-frames", four_participants("stack", 5));
  EXPECT_EQ(w.code, 1) << "5 s are too short for the whole stack\n" << w.err;
  check_robot_side(w);
  // The objects' frames: the ground truth of the same MPC tick, by name.
  int objects = 0;
  for (const TFMessage& m : w.tf) {
    if (!has_child(m, "blue_cube")) continue;
    const SceneSample* sc = scene_at(w, m.transforms()[0].header().stamp());
    if (!sc) continue;
    const auto truth = nodes::from_msg(*sc);
    ASSERT_EQ(m.transforms().size(), truth.size());
    for (std::size_t i = 0; i < truth.size(); ++i) {
      EXPECT_EQ(m.transforms()[i].child_frame_id(), truth[i].name);
      EXPECT_EQ(m.transforms()[i].header().frame_id(), "world");
      const auto& p = m.transforms()[i].transform().translation();
      EXPECT_EQ(Vec3(p.x(), p.y(), p.z()), truth[i].position);
    }
    ++objects;
  }
  EXPECT_GT(objects, 10);
}

TEST(ViewerTopics, TwoArmsFramesAndJointsCarryTheirArmsPrefixes) {
  const Watched w = watch("steak", four_participants("steak", 6));
  ASSERT_EQ(w.cell.arms.size(), 2u) << w.err;
  check_robot_side(w);
  ASSERT_FALSE(w.joints.empty());
  for (const std::string& name : w.joints.front().name())
    EXPECT_TRUE(name.rfind("left_", 0) == 0 || name.rfind("right_", 0) == 0) << name;
}

// The marker of (ns, id) in `m`, or null.
const Marker* find_marker(const MarkerArray& m, const std::string& ns, int id) {
  for (const Marker& k : m.markers())
    if (k.ns() == ns && k.id() == id && k.action() == kind::ADD) return &k;
  return nullptr;
}

std::size_t count_ns(const MarkerArray& m, const std::string& ns) {
  return static_cast<std::size_t>(
      std::count_if(m.markers().begin(), m.markers().end(),
                    [&](auto& k) { return k.ns() == ns && k.action() == kind::ADD; }));
}

TEST(ViewerTopics, TheSceneMarkersAreTheObjectsPlansGrippersAndKeepOutSpheres) {
  const Watched w = watch("stack-markers", four_participants("stack", 5));
  ASSERT_TRUE(w.matched) << w.err;
  ASSERT_FALSE(w.cell.arms.empty()) << w.err;
  const auto arms = episode::arm_setups(w.cell);
  int objects = 0, plans = 0, grippers = 0, keep_outs = 0;
  for (const MarkerArray& m : w.markers) {
    ASSERT_FALSE(m.markers().empty());
    const unsigned long long k = tick_of(w, m.markers()[0].header().stamp());
    const SceneSample* sc = scene_at(w, m.markers()[0].header().stamp());
    const auto truth = sc ? nodes::from_msg(*sc) : std::vector<ObjectState>{};
    if (count_ns(m, "objects") > 0 && sc) {  // the language participant's
      ASSERT_EQ(count_ns(m, "objects"), truth.size());
      ASSERT_EQ(count_ns(m, "labels"), truth.size());
      for (std::size_t i = 0; i < truth.size(); ++i) {
        const Marker* solid = find_marker(m, "objects", static_cast<int>(i));
        const Marker* label = find_marker(m, "labels", static_cast<int>(i));
        ASSERT_TRUE(solid && label);
        EXPECT_EQ(solid->text(), truth[i].name);
        EXPECT_EQ(label->text(), truth[i].name);
        EXPECT_EQ(label->type(), kind::TEXT_VIEW_FACING);
      }
      ++objects;
    }
    if (const Marker* plan = find_marker(m, "plan/arm", 0)) {  // the MPC's, with its solve's
      const auto tr = std::find_if(w.trajectories.begin(), w.trajectories.end(),
                                   [&](const Trajectory& t) { return t.tick() == k; });
      ASSERT_NE(tr, w.trajectories.end()) << "a plan drawn at tick " << k << " was sent";
      const mpc::MpcSolution sent = nodes::from_msg(*tr);
      const std::vector<Vec3>& positions = sent.arms.at(0).positions;
      EXPECT_EQ(plan->type(), kind::LINE_STRIP);
      ASSERT_EQ(plan->points().size(), positions.size());
      for (std::size_t i = 0; i < positions.size(); ++i)
        EXPECT_EQ(Vec3(plan->points()[i].x(), plan->points()[i].y(), plan->points()[i].z()),
                  positions[i]);
      ++plans;
    }
    if (const Marker* tcp = find_marker(m, "gripper/arm", 0)) {
      if (const RobotStates* st = state_at(w, tcp->header().stamp())) {
        const Vec3 fk = arms[0].model.forward(inputs_of(w, *st)[0].q).translation();
        const auto& p = tcp->pose().position();
        EXPECT_LT((Vec3(p.x(), p.y(), p.z()) - fk).norm(), 1e-9);
        ++grippers;
      }
    }
    // "Move ... avoiding the other cubes": 1.5 * cube.size - ||x - cube.position|| <= 0 for the
    // three other cubes, drawn at their positions with their radii.
    if (count_ns(m, "keep_out") == 3 && sc) {
      for (int i = 0; i < 3; ++i) {
        const Marker* s = find_marker(m, "keep_out", i);
        ASSERT_TRUE(s);
        const Vec3 c(s->pose().position().x(), s->pose().position().y(), s->pose().position().z());
        const auto cube = std::find_if(truth.begin(), truth.end(), [&](const ObjectState& o) {
          return (o.position - c).norm() < 1e-9;
        });
        ASSERT_NE(cube, truth.end()) << "a keep-out sphere at no cube";
        EXPECT_NE(cube->name, "red_cube") << "the one it goes to";
        EXPECT_NEAR(s->scale().x(), 2.0 * 1.5 * cube->size, 1e-9);
      }
      ++keep_outs;
    }
  }
  EXPECT_GT(objects, 10);
  EXPECT_GT(plans, 10);
  EXPECT_GT(grippers, 10);
  EXPECT_GT(keep_outs, 3);
}

TEST(ViewerTopics, CamerasLatchTheirOpticalFramesAndPerceptionFramesItsEstimate) {
  // The cameras, perception and the plan on its estimate, for 2 s of sim time in lockstep.
  const Watched w = watch(
      "perception",
      "nodes:\n"
      "  - {name: sim, node: sim, episode: true, args: [--task, stack, --time-limit, '2']}\n"
      "  - {name: front, node: camera, args: [--task, stack, --name, front]}\n"
      "  - {name: side, node: camera, args: [--task, stack, --name, side]}\n"
      "  - {name: perception, node: perception, args: [--task, stack, --cameras, 'front,side']}\n"
      "  - {name: language, node: language, args: [--task, stack, --scene, estimated]}\n"
      "  - {name: mpc, node: mpc, args: [--task, stack, --scene, estimated]}\n"
      "  - {name: tracker, node: tracker, args: [--task, stack]}\n",
      {"front", "side"});
  ASSERT_TRUE(w.matched) << w.err;
  ASSERT_EQ(w.calibrations.size(), 2u) << w.err;
  // /tf_static: world -> NAME_color_optical_frame where the camera's calibration puts it.
  const std::map<std::string, Edge> fixed = static_edges(w);
  for (const auto& [camera, yaml] : w.calibrations) {
    const auto frame = fixed.find(camera + "_color_optical_frame");
    ASSERT_NE(frame, fixed.end()) << camera;
    EXPECT_EQ(frame->second.parent, "world");
    const Eigen::Isometry3d want = perception::parse_calibration(yaml, camera).world_from_camera;
    EXPECT_LT((frame->second.pose.translation() - want.translation()).norm(), 1e-12);
    EXPECT_LT((frame->second.pose.linear() - want.linear()).norm(), 1e-12);
  }
  // /tf: perception's estimate of each MPC tick as estimated/NAME, the objects' truth by name.
  int estimated = 0;
  for (const TFMessage& m : w.tf) {
    if (m.transforms().empty() || m.transforms()[0].child_frame_id().rfind("estimated/", 0) != 0)
      continue;
    const unsigned long long k = tick_of(w, m.transforms()[0].header().stamp());
    const auto e = std::find_if(w.estimates.begin(), w.estimates.end(),
                                [&](const SceneSample& s) { return s.tick() == k; });
    ASSERT_NE(e, w.estimates.end()) << "an estimate framed at tick " << k << " was sent";
    const auto objects = nodes::from_msg(*e);
    ASSERT_EQ(m.transforms().size(), objects.size());
    for (std::size_t i = 0; i < objects.size(); ++i) {
      EXPECT_EQ(m.transforms()[i].child_frame_id(), "estimated/" + objects[i].name);
      const auto& p = m.transforms()[i].transform().translation();
      EXPECT_EQ(Vec3(p.x(), p.y(), p.z()), objects[i].position);
    }
    ++estimated;
  }
  EXPECT_GT(estimated, 5);
  EXPECT_TRUE(std::any_of(w.tf.begin(), w.tf.end(), [](const TFMessage& m) {
    return has_child(m, "blue_cube");
  })) << "the simulator's truth beside the estimate";
}

}  // namespace
}  // namespace narrate
