#include "narrate/runner/in_process.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>

#include "narrate/episode/language_designer.hpp"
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

Feedback parse_feedback(const std::string& spec) {
  // AT_SECONDS:tp|od:TEXT
  const auto a = spec.find(':');
  const auto b = a == std::string::npos ? a : spec.find(':', a + 1);
  if (b == std::string::npos)
    throw InputError("--feedback \"" + spec + "\": expected AT_SECONDS:tp|od:TEXT");
  Feedback f;
  const std::string at = spec.substr(0, a), who = spec.substr(a + 1, b - a - 1);
  try {
    std::size_t used = 0;
    f.at_s = std::stod(at, &used);
    if (used != at.size() || !std::isfinite(f.at_s) || f.at_s < 0.0)
      throw std::invalid_argument(at);
  } catch (const std::exception&) {
    throw InputError("--feedback \"" + spec + "\": \"" + at + "\" is not a time in seconds >= 0");
  }
  if (who != "tp" && who != "od")
    throw InputError("--feedback \"" + spec + "\": \"" + who +
                     "\" must be tp (Task Planner) or od (Optimization Designer)");
  f.to_task_planner = who == "tp";
  f.text = spec.substr(b + 1);
  if (f.text.find_first_not_of(" \t") == std::string::npos)
    throw InputError("--feedback \"" + spec + "\": the message is empty");
  return f;
}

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
  // The plan: scripted, or the Task Planner's answer to the query for the scene as it is.
  std::shared_ptr<episode::Designer> designer = options.designer;
  std::shared_ptr<episode::LanguageDesigner> language;
  std::vector<episode::Step> steps = options.plan;
  RunResult r;
  const auto note_plan = [&](const std::vector<episode::Step>& plan, const std::string& title) {
    if (options.progress) options.progress(title);
    for (std::size_t i = 0; i < plan.size(); ++i) {
      r.plan.push_back(language::describe(plan[i].task));
      if (options.progress)
        options.progress("  " + std::to_string(i + 1) + ". " + plan[i].task.text);
    }
  };
  bool planning_failed = false;
  if (steps.empty() && options.llm) {
    language = std::make_shared<episode::LanguageDesigner>(*options.llm, task_arms(options.task),
                                                           options.design_attempts);
    designer = language;
    const SceneState start = world.scene_state();
    std::vector<std::string> grippers(start.arms.size(), "open");
    try {
      steps = language->plan(query, start, grippers);
      note_plan(steps, "plan (" + designer->describe() + ") for \"" + query + "\":");
    } catch (const InputError& e) {
      // The Task Planner gave no usable plan: Cd, the arms hold.
      planning_failed = true;
      r.reasons.push_back(std::string("code failure (no usable plan): ") + e.what());
      if (options.progress) options.progress(std::string("no usable plan: ") + e.what());
    }
  }
  if (!designer) designer = std::make_shared<episode::ScriptedDesigner>();
  if (steps.empty() && !planning_failed) throw InputError("run: no plan and no language backend");
  if (!planning_failed) {
    if (options.plan.size()) note_plan(steps, "plan (plan file):");
    ep.set_plan(steps, designer);
  }
  std::vector<Feedback> feedback = options.feedback;
  std::stable_sort(feedback.begin(), feedback.end(),
                   [](const Feedback& a, const Feedback& b) { return a.at_s < b.at_s; });
  std::size_t next_feedback = 0;
  const auto deliver = [&](const Feedback& f) {
    if (options.progress)
      options.progress(
          line(world.time(), std::string("feedback to the ") +
                                 (f.to_task_planner ? "Task Planner" : "Optimization Designer") +
                                 ": " + f.text));
    if (!language) {
      if (options.progress) options.progress("  ignored: a scripted plan takes no feedback");
      return;
    }
    if (!f.to_task_planner) {
      ep.executive().feedback(f.text);
      return;
    }
    try {
      const auto& ex = ep.executive();
      auto plan =
          language->replan(f.text, ep.scene(), ex.gripper_facts(ep.scene()), ex.steps_done());
      note_plan(plan, "new plan:");
      ep.executive().replace_remaining(std::move(plan));
    } catch (const std::exception& e) {
      if (options.progress) options.progress(std::string("  the plan stays: ") + e.what());
    }
  };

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
  double ee_distance = 0.0;
  std::vector<Vec3> last_tcp;
  int frame = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  if (planning_failed) {
    // Nothing to execute: the arms hold while the judge watches the scene settle.
    for (const auto& n : world_names) world.hold(n);
    while (world.time() < std::min(limit, options.settle_time)) {
      world.step();
      monitor.observe(world.snapshot());
    }
  }
  long ticks = 0;
  while (!planning_failed && world.time() < limit) {
    const double t = world.time();
    while (next_feedback < feedback.size() && feedback[next_feedback].at_s <= t + 1e-9)
      deliver(feedback[next_feedback++]);
    if (options.poll_feedback && ticks % ep.mpc_every() == 0)
      if (const auto f = options.poll_feedback()) deliver(*f);
    ++ticks;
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
      options.progress(line(e.t, episode::describe(e, ep.executive().steps_total())));
    }
    world.step();
    const sim::Snapshot snap = world.snapshot();
    monitor.observe(snap);
    for (std::size_t i = 0; i < snap.grippers.size(); ++i) {  // end-effector path length
      if (i < last_tcp.size()) ee_distance += (snap.grippers[i].tcp.position - last_tcp[i]).norm();
      if (i >= last_tcp.size())
        last_tcp.push_back(snap.grippers[i].tcp.position);
      else
        last_tcp[i] = snap.grippers[i].tcp.position;
    }
    if (options.observe) options.observe(snap);
    if (video && world.time() * 30.0 >= frame) {
      video->write(renderer.render_color(world.visuals(), *viewer, 1));
      ++frame;
    }
    if (options.real_time) {
      const auto due = wall0 + std::chrono::duration<double>(world.time());
      if (due > std::chrono::steady_clock::now()) std::this_thread::sleep_until(due);
    }
    if (ep.finished() && finished_at < 0.0) finished_at = world.time();
    if (finished_at >= 0.0 && world.time() - finished_at >= options.settle_time) break;
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (video) video->close();

  const sim::Verdict v = monitor.verdict();
  r.designer = designer->describe();
  r.query = query;
  r.code_failure = ep.code_failure() || planning_failed;
  r.success = v.success && !r.code_failure;
  r.collision = v.collision;
  r.planning_failure = !r.success && !r.code_failure;  // Cd is its own category
  r.time_s = r.success && finished_at >= 0.0 ? finished_at : world.time();
  r.statistics = ep.statistics();
  r.ee_distance_m = ee_distance;
  r.steps_done = ep.executive().steps_done();
  r.steps_total = ep.executive().steps_total();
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
