#include "cell_frames.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "narrate/nodes/topics.hpp"
#include "ros_time.hpp"
#include "viewer_msgs.hpp"

namespace narrate::nodes {
namespace {

constexpr double kFrameRate = 100.0;  // Hz of sim time: RViz's and Foxglove's pace is far less

// The arm's prefix in the composed URDF (description.cpp's cell_urdf()).
std::string prefix_of(const episode::ArmDescription& a) {
  return a.name.empty() ? "" : a.name + "_";
}

}  // namespace

int frame_ticks(double control_period) {
  if (!(control_period > 0.0)) return 1;
  return std::max(1, static_cast<int>(std::lround(1.0 / (kFrameRate * control_period))));
}

CellFrames::CellFrames(const std::string& urdf, const episode::CellDescription& cell)
    : d_(sim::parse_urdf(urdf, ".", std::string(topic::kRobotDescription))) {
  for (const sim::Joint& j : d_.joints) origins_.push_back(j.origin.isometry());
  for (int j = 0; j < static_cast<int>(d_.joints.size()); ++j) {
    const sim::Joint& joint = d_.joints[static_cast<std::size_t>(j)];
    if (joint.parent_link == d_.root_link && !joint.movable()) {
      placed_.push_back(j);
      continue;
    }
    const int slot = static_cast<int>(names_.size());
    if (joint.movable()) measure(cell, j);
    posed_.push_back({j, static_cast<int>(names_.size()) > slot ? slot : -1});
  }
  if (!unmeasured_.empty())
    spdlog::warn(
        "/joint_states: {} moving joint(s) of the cell's URDF are not measured (the first: "
        "{}); posed at their zero on /tf",
        unmeasured_.size(), unmeasured_.front());
}

// Finds which arm measures moving joint `joint` (a controlled joint or a finger, by its prefixed
// name) and gives it the next slot; else it is unmeasured.
void CellFrames::measure(const episode::CellDescription& cell, int joint) {
  const std::string& name = d_.joints[static_cast<std::size_t>(joint)].name;
  for (std::size_t a = 0; a < cell.arms.size(); ++a) {
    const episode::ArmDescription& arm = cell.arms[a];
    const std::string prefix = prefix_of(arm);
    for (std::size_t i = 0; i < arm.joints.size(); ++i)
      if (prefix + arm.joints[i].name == name) {
        names_.push_back(name);
        sources_.push_back({a, static_cast<int>(i)});
        return;
      }
    for (const std::string& f : arm.finger_joints)
      if (prefix + f == name) {
        names_.push_back(name);
        sources_.push_back({a, -1});
        return;
      }
  }
  unmeasured_.push_back(name);
}

tf2_msgs::msg::TFMessage CellFrames::static_frames() const {
  tf2_msgs::msg::TFMessage out;
  for (int j : placed_) {
    const sim::Joint& joint = d_.joints[static_cast<std::size_t>(j)];
    geometry_msgs::msg::TransformStamped f;
    f.header(header_of(0.0, d_.links[static_cast<std::size_t>(joint.parent_link)].name));
    f.child_frame_id(d_.links[static_cast<std::size_t>(joint.child_link)].name);
    f.transform(to_transform(origins_[static_cast<std::size_t>(j)]));
    out.transforms().push_back(std::move(f));
  }
  return out;
}

sensor_msgs::msg::JointState CellFrames::joint_state() const {
  sensor_msgs::msg::JointState js;
  js.name(names_);
  js.position(std::vector<double>(names_.size(), 0.0));
  return js;
}

void CellFrames::fill(double t, const std::vector<episode::ArmInput>& in,
                      sensor_msgs::msg::JointState& js) const {
  js.header().stamp(to_time(t));
  std::vector<double>& q = js.position();
  for (std::size_t s = 0; s < sources_.size() && s < q.size(); ++s) {
    const Source& src = sources_[s];
    if (src.arm >= in.size()) continue;  // a state that does not fit keeps the last value
    const episode::ArmInput& arm = in[src.arm];
    if (src.joint < 0)
      q[s] = arm.gripper_width / 2.0;
    else if (src.joint < arm.q.size())
      q[s] = arm.q[src.joint];
  }
}

tf2_msgs::msg::TFMessage CellFrames::link_frames() const {
  tf2_msgs::msg::TFMessage out;
  for (const Posed& p : posed_) {
    const sim::Joint& joint = d_.joints[static_cast<std::size_t>(p.joint)];
    geometry_msgs::msg::TransformStamped f;
    f.header().frame_id(d_.links[static_cast<std::size_t>(joint.parent_link)].name);
    f.child_frame_id(d_.links[static_cast<std::size_t>(joint.child_link)].name);
    f.transform(to_transform(origins_[static_cast<std::size_t>(p.joint)]));
    out.transforms().push_back(std::move(f));
  }
  return out;
}

void CellFrames::fill(const sensor_msgs::msg::JointState& js, tf2_msgs::msg::TFMessage& tf) const {
  auto& out = tf.transforms();
  for (std::size_t i = 0; i < posed_.size() && i < out.size(); ++i) {
    const Posed& p = posed_[i];
    out[i].header().stamp(js.header().stamp());
    if (p.slot < 0) continue;  // fixed: its origin, set once
    const sim::Joint& joint = d_.joints[static_cast<std::size_t>(p.joint)];
    const double v = js.position()[static_cast<std::size_t>(p.slot)];
    Eigen::Isometry3d t = origins_[static_cast<std::size_t>(p.joint)];
    if (joint.type == sim::JointType::Prismatic)
      t.translate(joint.axis * v);
    else
      t.rotate(Eigen::AngleAxisd(v, joint.axis));
    out[i].transform(to_transform(t));
  }
}

FramePublisher::FramePublisher(dds::Bus& bus, const CellFrames& frames, int every)
    : frames_(frames),
      every_(static_cast<unsigned long long>(std::max(every, 1))),
      static_(bus, topic::kTfStatic, dds::TopicKind::Latched),
      tf_(bus, topic::kTf, dds::TopicKind::Latched),
      joints_(bus, topic::kJointStates, dds::TopicKind::Sampled),
      js_(frames.joint_state()),
      links_(frames.link_frames()) {
  tf2_msgs::msg::TFMessage placed = frames.static_frames();
  static_.write(placed);
}

void FramePublisher::arms(unsigned long long k, double t,
                          const std::vector<episode::ArmInput>& in) {
  if (k % every_ != 0) return;
  frames_.fill(t, in, js_);
  joints_.write(js_);
  frames_.fill(js_, links_);
  tf_.write(links_);
}

void FramePublisher::objects(double t, const std::vector<ObjectState>& objects) {
  if (objects.empty()) return;
  tf2_msgs::msg::TFMessage f = object_frames(t, objects);
  tf_.write(f);
}

}  // namespace narrate::nodes
