#include "narrate/runner/episode_parts.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>

#include "narrate/core/error.hpp"
#include "narrate/sim/bounds.hpp"
#include "narrate/sim/camera_noise.hpp"

namespace narrate::runner {

namespace {

// The controlled joints of a robot, the ones the simulator takes commands for.
std::vector<episode::JointDescription> controlled_joints(const sim::RobotSpec& spec) {
  std::vector<episode::JointDescription> joints;
  for (int j : spec.arm_joints()) {
    const sim::Joint& joint = spec.description.joints[static_cast<std::size_t>(j)];
    const sim::JointLimits& l = joint.limits;
    // A continuous joint's range is the tracker model's +-1e9 (no limit).
    joints.push_back(
        {joint.name, l.bounded ? l.lower : -1e9, l.bounded ? l.upper : 1e9, l.velocity, l.effort});
  }
  return joints;
}

episode::ArmDescription arm_description(const sim::RobotPlacement& r, bool single) {
  const sim::RobotDescription& d = r.spec.description;
  episode::ArmDescription a;
  a.name = single ? "" : r.name;
  a.model = d.name;
  a.urdf = r.spec.urdf.empty() ? read_text_file(d.source) : r.spec.urdf;
  a.base_link = d.links[static_cast<std::size_t>(d.root_link)].name;
  a.tool_link = r.spec.tcp_link;
  a.base_position = r.base.position;
  a.base_orientation = r.base.orientation;
  a.joints = controlled_joints(r.spec);
  a.home = r.spec.home;
  a.finger_joints = r.spec.finger_joints;
  a.gripper_max_width = r.spec.max_opening();
  a.max_grasp_force = r.spec.max_grasp_force;
  a.finger_speed = r.spec.finger_speed;
  a.hand = sim::hand_box(r.spec);  // the planner is told the hand's size
  return a;
}

}  // namespace

episode::CellDescription cell_description(const sim::SceneSpec& scene) {
  episode::CellDescription cell;
  cell.source = "sim";
  cell.control_period = sim::WorldOptions{}.time_step;
  for (const auto& r : scene.robots)
    cell.arms.push_back(arm_description(r, scene.robots.size() == 1));
  return cell;
}

std::vector<episode::ArmSetup> episode_arms(const sim::SceneSpec& scene) {
  return episode::arm_setups(cell_description(scene));
}

// ---- SimulatedEpisode ----------------------------------------------------------------------

namespace {

sim::SceneSpec scene_of(const RunOptions& o) {
  return sim::make_scene(sim::parse_task(o.task), o.seed, o.robot);
}

}  // namespace

SimulatedEpisode::SimulatedEpisode(const RunOptions& options)
    : options_(options),
      scene_(scene_of(options)),
      query_(options.query.empty() ? scene_.query : options.query),
      world_(sim::build_world(scene_)),
      monitor_(scene_, sim::parse_query(scene_, query_)),
      limit_(options.time_limit > 0.0 ? options.time_limit : scene_.time_limit),
      wall0_(std::chrono::steady_clock::now()) {
  for (const auto& r : scene_.robots) robots_.push_back(r.name);
  if (!options.video_path.empty()) {
    viewer_ = &scene_.camera("viewer");
    video_ = std::make_unique<sim::VideoWriter>(options.video_path, viewer_->intrinsics.width,
                                                viewer_->intrinsics.height, 30.0);
  }
}

SimulatedEpisode::~SimulatedEpisode() {
  try {
    if (video_) video_->close();
  } catch (const std::exception& e) {
    spdlog::error("video: {}", e.what());
  }
}

std::vector<episode::ArmInput> SimulatedEpisode::inputs() const {
  std::vector<episode::ArmInput> in(robots_.size());
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const sim::JointState js = world_.joint_state(robots_[i]);
    in[i].q = Eigen::Map<const Eigen::VectorXd>(js.position.data(),
                                                static_cast<Eigen::Index>(js.position.size()));
    in[i].qd = Eigen::Map<const Eigen::VectorXd>(js.velocity.data(),
                                                 static_cast<Eigen::Index>(js.velocity.size()));
    in[i].gripper_width = world_.gripper(robots_[i]).width;
  }
  return in;
}

std::vector<ObjectState> SimulatedEpisode::objects() const { return world_.scene_state().objects; }

language::ChatImage SimulatedEpisode::front_view() const {
  const sim::Camera& camera = scene_.camera("front");
  // The frame index is the physics step: the noise of a view depends on when it was taken.
  const auto frame = static_cast<std::uint64_t>(std::llround(world_.time() / world_.time_step()));
  const sim::SensorImages images =
      sim::render_sensor(renderer_, world_.visuals(), camera, sim::sensor_model_for(camera.name),
                         options_.seed, frame);
  return {"image/png", sim::encode_png(images.color)};
}

void SimulatedEpisode::apply(const std::vector<episode::ArmOutput>& out) {
  if (out.size() != robots_.size())
    throw InputError("simulator: commands for " + std::to_string(out.size()) +
                     " arms, the scene has " + std::to_string(robots_.size()));
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    world_.set_joint_torques(
        robots_[i], std::span<const double>(out[i].torque.data(),
                                            static_cast<std::size_t>(out[i].torque.size())));
    if (out[i].gripper)
      world_.set_gripper(robots_[i], {out[i].gripper->width, out[i].gripper->max_force});
  }
}

void SimulatedEpisode::hold_arms() {
  for (const auto& n : robots_) world_.hold(n);
}

void SimulatedEpisode::step() {
  world_.step();
  const sim::Snapshot snap = world_.snapshot();
  monitor_.observe(snap);
  for (std::size_t i = 0; i < snap.grippers.size(); ++i) {  // end-effector path length
    if (i < last_tcp_.size()) {
      ee_distance_[i] += (snap.grippers[i].tcp.position - last_tcp_[i]).norm();
      last_tcp_[i] = snap.grippers[i].tcp.position;
    } else {
      last_tcp_.push_back(snap.grippers[i].tcp.position);
      ee_distance_.push_back(0.0);
      ee_arm_.push_back(snap.grippers[i].robot);
    }
  }
  if (options_.observe) options_.observe(snap);
  if (video_ && world_.time() * 30.0 >= frame_) {
    video_->write(renderer_.render_color(world_.visuals(), *viewer_, 1));
    ++frame_;
  }
  if (options_.real_time) {
    const auto due = wall0_ + std::chrono::duration<double>(world_.time());
    if (due > std::chrono::steady_clock::now()) std::this_thread::sleep_until(due);
  }
}

void SimulatedEpisode::mark_finished() {
  if (finished_at_ < 0.0) finished_at_ = world_.time();
}

bool SimulatedEpisode::over() const {
  if (world_.time() >= limit_) return true;
  return finished_at_ >= 0.0 && world_.time() - finished_at_ >= options_.settle_time;
}

RunResult SimulatedEpisode::result(bool code_failure, bool plan_finished) const {
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  const sim::Verdict v = monitor_.verdict();
  RunResult r;
  r.query = query_;
  r.code_failure = code_failure;
  r.success = v.success && !code_failure;
  r.collision = v.collision;
  r.planning_failure = !r.success && !code_failure;  // Cd is its own category
  r.time_s = r.success && finished_at_ >= 0.0 ? finished_at_ : world_.time();
  for (std::size_t i = 0; i < ee_distance_.size(); ++i) {
    r.ee_distance_m += ee_distance_[i];
    r.ee_distance_per_arm_m[ee_arm_[i]] = ee_distance_[i];
  }
  r.real_time_factor = wall > 0.0 ? world_.time() / wall : 0.0;
  r.reasons = v.reasons;
  for (const auto& c : v.collisions) r.reasons.push_back("collision: " + c);
  if (code_failure) r.reasons.push_back("code failure (no usable formulation)");
  if (!plan_finished) r.reasons.push_back("time limit reached");
  for (const auto& m : v.measures) r.measures.emplace_back(m.name, m.value);
  for (const auto& o : world_.snapshot().objects)
    if (!o.fixed)
      r.final_objects[o.name] = {o.pose.position.x(), o.pose.position.y(), o.pose.position.z()};
  return r;
}

}  // namespace narrate::runner
