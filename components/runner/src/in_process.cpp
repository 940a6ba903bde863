#include "narrate/runner/in_process.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <memory>

#include "narrate/sim/checkers.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/scenes.hpp"
#include "narrate/sim/video.hpp"

namespace narrate::runner {
namespace {

std::string line(double t, const std::string& text) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "t=%6.2f s  ", t);
  return buf + text;
}

}  // namespace

std::vector<std::string> task_arms(const std::string& task) {
  return sim::is_dual_arm(sim::parse_task(task)) ? std::vector<std::string>{"left", "right"}
                                                 : std::vector<std::string>{""};
}

RunResult run_episode(const RunOptions& options) {
  const sim::Task task = sim::parse_task(options.task);
  const sim::SceneSpec scene = sim::make_scene(task, options.seed);
  const std::string query = options.query.empty() ? scene.query : options.query;
  sim::World world = sim::build_world(scene);
  sim::EpisodeMonitor monitor(scene, sim::parse_query(task, query));

  // Arms: the world's robots, named as the dialect names them, each with a model built from
  // the same URDF the simulator loaded.
  const bool single = scene.robots.size() == 1;
  std::vector<std::string> world_names;
  std::vector<episode::ArmSetup> arms;
  for (const auto& r : scene.robots) {
    const sim::RobotDescription& d = r.spec.description;
    tracker::ChainSpec chain;
    chain.base_link = d.links[d.root_link].name;
    chain.tip_link = r.spec.tcp_link;
    chain.world_to_base = world.base_pose(r.name).isometry();
    episode::ArmSetup a{
        single ? "" : r.name, tracker::RobotModel::from_urdf_file(d.source, chain), {}, {}};
    a.tracker.rest_posture = Eigen::Map<const Eigen::VectorXd>(
        r.spec.home.data(), static_cast<Eigen::Index>(r.spec.home.size()));
    a.gripper.grasp_force = std::min(a.gripper.grasp_force, r.spec.max_grasp_force);
    arms.push_back(std::move(a));
    world_names.push_back(r.name);
  }

  mpc::MpcOptions mpc = options.mpc;
  mpc.max_solve_time_s = std::max(mpc.max_solve_time_s, 5.0);  // lockstep: never wall-clock bound
  episode::Episode ep(std::move(arms), mpc, options.progression, world.time_step());
  episode::Designer designer = options.designer;
  if (!designer)
    designer = [](const episode::Step& s, int, const SceneState&) {
      if (!s.od) throw InputError("step \"" + s.task.text + "\" has no formulation");
      return *s.od;
    };
  ep.set_plan(options.plan, designer);

  std::unique_ptr<sim::VideoWriter> video;
  sim::Renderer renderer;
  const sim::Camera* viewer = nullptr;
  if (!options.video_path.empty()) {
    viewer = &scene.camera("viewer");
    video = std::make_unique<sim::VideoWriter>(options.video_path, viewer->intrinsics.width,
                                               viewer->intrinsics.height, 30.0);
  }

  const double limit = options.time_limit > 0.0 ? options.time_limit : scene.time_limit;
  const auto objects = [&world] { return world.scene_state().objects; };
  std::vector<episode::ArmInput> inputs(world_names.size());
  double finished_at = -1.0;
  int frame = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  while (world.time() < limit) {
    const double t = world.time();
    for (std::size_t i = 0; i < world_names.size(); ++i) {
      const sim::JointState js = world.joint_state(world_names[i]);
      inputs[i].q = Eigen::Map<const Eigen::VectorXd>(
          js.position.data(), static_cast<Eigen::Index>(js.position.size()));
      inputs[i].qd = Eigen::Map<const Eigen::VectorXd>(
          js.velocity.data(), static_cast<Eigen::Index>(js.velocity.size()));
      inputs[i].gripper_width = world.gripper(world_names[i]).width;
    }
    const std::vector<episode::ArmOutput> out = ep.tick(t, inputs, objects);
    for (std::size_t i = 0; i < world_names.size(); ++i) {
      world.set_joint_torques(
          world_names[i], std::span<const double>(out[i].torque.data(),
                                                  static_cast<std::size_t>(out[i].torque.size())));
      if (out[i].gripper)
        world.set_gripper(world_names[i], {out[i].gripper->width, out[i].gripper->max_force});
    }
    for (const episode::Event& e : ep.take_events()) {
      if (e.kind == episode::Event::Kind::StepStarted && spdlog::should_log(spdlog::level::debug)) {
        std::string where;
        for (const auto& o : world.snapshot().objects)
          if (!o.fixed) {
            char buf[96];
            std::snprintf(buf, sizeof buf, " %s=(%.3f %.3f %.3f)", o.name.c_str(),
                          o.pose.position.x(), o.pose.position.y(), o.pose.position.z());
            where += buf;
          }
        for (std::size_t i = 0; i < world_names.size(); ++i)
          where += " " + world_names[i] +
                   ".width=" + std::to_string(world.gripper(world_names[i]).width);
        spdlog::debug("t={:.3f} step {} starts;{}", e.t, e.step + 1, where);
      }
      if (!options.progress) continue;
      const std::string n = std::to_string(e.step + 1) + "/" + std::to_string(ep.step_count());
      switch (e.kind) {
        case episode::Event::Kind::StepStarted:
          options.progress(line(e.t, "step " + n + ": " + e.text));
          break;
        case episode::Event::Kind::StepEnded:
          options.progress(line(e.t, "step " + n + " done (" + e.text + ")"));
          break;
        case episode::Event::Kind::CodeFailure:
          options.progress(line(e.t, "step " + n + ": no usable formulation: " + e.text));
          break;
        case episode::Event::Kind::SolveHold:
          options.progress(line(e.t, "step " + n + ": MPC holds: " + e.text));
          break;
        case episode::Event::Kind::Finished:
          options.progress(line(e.t, "plan finished"));
          break;
      }
    }
    world.step();
    const sim::Snapshot snap = world.snapshot();
    monitor.observe(snap);
    if (options.observe) options.observe(snap);
    if (video && world.time() * 30.0 >= frame) {
      video->write(renderer.render_color(world.visuals(), *viewer, 1));
      ++frame;
    }
    if (ep.finished() && finished_at < 0.0) finished_at = world.time();
    if (finished_at >= 0.0 && world.time() - finished_at >= options.settle_time) break;
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (video) video->close();

  const sim::Verdict v = monitor.verdict();
  RunResult r;
  r.code_failure = ep.code_failure();
  r.success = v.success && !r.code_failure;
  r.collision = v.collision;
  r.planning_failure = !r.success;
  r.time_s = r.success && finished_at >= 0.0 ? finished_at : world.time();
  r.statistics = ep.statistics();
  r.ee_distance_m = r.statistics.ee_distance;
  r.steps_done = std::min(ep.current_step(), ep.step_count());
  r.steps_total = ep.step_count();
  r.real_time_factor = wall > 0.0 ? world.time() / wall : 0.0;
  r.reasons = v.reasons;
  for (const auto& c : v.collisions) r.reasons.push_back("collision: " + c);
  if (r.code_failure) r.reasons.push_back("code failure (no usable formulation)");
  if (!ep.finished())
    r.reasons.push_back("time limit reached at step " + std::to_string(r.steps_done + 1));
  for (const auto& m : v.measures) r.measures.emplace_back(m.name, m.value);
  for (const auto& o : world.snapshot().objects)
    if (!o.fixed)
      r.final_objects[o.name] = {o.pose.position.x(), o.pose.position.y(), o.pose.position.z()};
  return r;
}

}  // namespace narrate::runner
