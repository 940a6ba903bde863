#include "narrate/runner/in_process.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>
#include <utility>

#include "narrate/runner/episode_parts.hpp"
#include "narrate/runner/scene_perception.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::runner {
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
  SimulatedEpisode sim(options);
  const std::vector<std::string> names = task_arms(options.task);
  mpc::MpcOptions mpc = options.mpc;
  mpc.max_solve_time_s = std::max(mpc.max_solve_time_s, 5.0);  // lockstep: never wall-clock bound
  episode::Episode ep(episode_arms(sim.scene()), mpc, options.progression, sim.tick_period());
  EpisodePlan plan(options, names);
  std::optional<ScenePerception> perception;
  std::optional<SimCameras> cameras;
  std::optional<perception::ColorImage> front;  // the front camera's newest image (--vision)
  if (options.perception.enabled) {
    perception.emplace(perception_setup_of(sim.scene(), options.perception, options.seed),
                       episode_arms(sim.scene()), options.perception, sim.tick_period());
    cameras.emplace(sim.scene(), options.perception.cameras, options.seed,
                    options.perception.frame_period_s);
  }
  // What the language and MPC blocks plan on (asked at MPC ticks): the truth, or perception's
  // estimate of it, from the cameras' frames of this instant when one is due.
  const auto objects = [&] {
    std::vector<ObjectState> truth = sim.objects();
    if (!perception) return truth;
    const double t = sim.time();
    const auto arms = sim.inputs();
    if (perception->frame_due(t)) {
      const std::vector<perception::CameraFrame> frames = cameras->capture(t, arms, truth);
      if (options.vision)
        for (const auto& f : frames)
          if (f.camera == "front") front = f.color;
      perception->take_frames(t, arms, frames, &truth);
    }
    std::vector<ObjectState> estimate = perception->objects(t, arms);
    return options.perception.plan_on_estimate ? estimate : truth;
  };
  long stale_waits = 0;
  // The Task Planner's image (--vision): the front camera's newest frame when the cameras run
  // (what the language participant reads from the camera participant), else a view rendered at
  // the request.
  if (perception)
    plan.set_view([&front] {
      if (!front) throw InputError("vision: the front camera has delivered no frame");
      return chat_image_of(*front);
    });
  else
    plan.set_view([&sim] { return sim.front_view(); });
  sim.start_clock();  // tick 0: the plan is made at it, as in the multi-process run
  const bool planned =
      plan.start(sim.query(), ep.observe(sim.time(), sim.inputs(), objects()), ep.executive());
  if (!planned) {
    // Nothing to execute: the arms hold while the judge watches the scene settle.
    sim.hold_arms();
    while (sim.time() < std::min(sim.limit(), options.settle_time)) sim.step();
  }
  long ticks = 0;
  // The answer to the previous tick's state, which drives this tick's step, and whether the
  // plan was finished when it was made (command_tick_of_step).
  std::optional<std::pair<std::vector<episode::ArmOutput>, bool>> due;
  while (planned && !sim.over()) {
    const double t = sim.time();
    plan.deliver_due(t, ticks % ep.mpc_every() == 0, ep.scene(), ep.executive());
    ++ticks;
    std::pair<std::vector<episode::ArmOutput>, bool> answer;
    answer.first = ep.tick(t, sim.inputs(), objects);
    answer.second = ep.finished();
    for (const episode::Event& e : ep.take_events()) {
      stale_waits += is_stale_wait(e);
      if (options.progress)
        options.progress(progress_line(e.t, episode::describe(e, ep.executive().steps_total())));
    }
    if (!due) due = answer;  // tick 0
    sim.apply(due->first);
    sim.step();
    if (due->second) sim.mark_finished();
    due = std::move(answer);
  }
  RunResult r = sim.result(ep.code_failure() || !planned, !planned || ep.finished());
  if (!planned) r.reasons.insert(r.reasons.begin(), plan.error());
  if (planned && !ep.finished())
    r.reasons.back() += " at step " + std::to_string(ep.executive().steps_done() + 1);
  r.designer = plan.designer();
  r.plan = plan.plan();
  r.statistics = ep.statistics();
  r.steps_done = ep.executive().steps_done();
  r.steps_total = ep.executive().steps_total();
  if (perception) {
    r.perception = perception->figures();
    r.perception->calibration = calibration_lines(sim.scene(), r.perception->cameras);
    r.perception->stale_waits = stale_waits;
    r.perception->planned_on_estimate = options.perception.plan_on_estimate;
  }
  return r;
}

}  // namespace narrate::runner
