// Simulator figures (printed, never asserted): real-time factor of the physics alone at 1 kHz with
// the arms held by gravity compensation, and the time to render one 640 x 480 RGB-D frame.
//   narrate_bench_sim [--seconds S] [--frames N]

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "narrate/sim/checkers.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/scenes.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using narrate::sim::Task;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Sim seconds per wall second over `sim_seconds` of physics with gravity-compensated arms;
// with `judge`, an episode monitor also observes every step.
double real_time_factor(Task task, double sim_seconds, bool judge = false) {
  const narrate::sim::SceneSpec scene = narrate::sim::make_scene(task, 1);
  narrate::sim::World w = narrate::sim::build_world(scene);
  narrate::sim::EpisodeMonitor monitor(scene, narrate::sim::parse_query(scene, scene.query));
  const auto robots = w.robot_names();
  const int ticks = static_cast<int>(sim_seconds / w.time_step());
  const auto t0 = Clock::now();
  for (int i = 0; i < ticks; ++i) {
    for (const auto& r : robots) w.set_joint_torques(r, w.gravity_torques(r));
    w.step();
    if (judge) monitor.observe(w.snapshot());
  }
  return sim_seconds / seconds_since(t0);
}

}  // namespace

int main(int argc, char** argv) {
  double sim_seconds = 10.0;
  int frames = 30;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seconds") sim_seconds = std::atof(argv[i + 1]);
    if (a == "--frames") frames = std::atoi(argv[i + 1]);
  }
  std::printf("simulator benchmark (physics at 1 kHz, arms held by gravity compensation)\n");
  const double rtf_stack = real_time_factor(Task::Stack, sim_seconds);
  std::printf("  physics, single arm, Stack scene:      %7.1f x real time   (target >= 20)\n",
              rtf_stack);
  const double rtf_cook = real_time_factor(Task::CookSteak, sim_seconds);
  std::printf("  physics, two arms, Cook Steak scene:   %7.1f x real time   (target >= 10)\n",
              rtf_cook);

  std::printf("  the same with the episode judge observing every step:\n");
  std::printf("    Stack %.1f x, Cook Steak %.1f x\n",
              real_time_factor(Task::Stack, sim_seconds, true),
              real_time_factor(Task::CookSteak, sim_seconds, true));

  const narrate::sim::SceneSpec scene = narrate::sim::make_scene(Task::Stack, 1);
  narrate::sim::World w = narrate::sim::build_world(scene);
  const narrate::sim::Renderer renderer;
  for (const char* cam : {"front", "viewer"}) {
    const narrate::sim::Camera& camera = scene.camera(cam);
    const auto shapes = w.visuals();
    renderer.render(shapes, camera);  // warm up
    const auto t0 = Clock::now();
    for (int i = 0; i < frames; ++i) renderer.render(w.visuals(), camera);
    const double ms = 1e3 * seconds_since(t0) / frames;
    std::printf("  render 640x480 RGB-D, %-6s camera:    %7.1f ms per frame  (target <= 30)\n", cam,
                ms);
  }
  return 0;
}
