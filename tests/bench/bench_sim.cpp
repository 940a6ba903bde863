// Simulator figures (printed, never asserted): real-time factor of the physics alone at 1 kHz with
// the arms held by gravity compensation, and the time to render 640 x 480 RGB-D frames: one camera
// alone, both perception cameras of one instant together (Renderer::render_views), their depth
// alone (render_depths, the robot self-filter's pass) and the sensor noise. A checksum of the
// images tells two builds' pixels apart.
//   narrate_bench_sim [--seconds S] [--frames N] [--render-only]

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "narrate/core/fnv1a.hpp"
#include "narrate/core/statistics.hpp"
#include "narrate/sim/camera_noise.hpp"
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

// Wall and processor (all threads) milliseconds of one call: the machine may be shared, and the
// processor time is what the others' load leaves alone.
struct FrameTime {
  double wall_ms = 0.0;
  double cpu_ms = 0.0;
};

// Medians over `frames` calls of `f` (after one to warm up).
template <typename F>
FrameTime median_ms(int frames, F&& f) {
  f();
  std::vector<double> wall, cpu;
  for (int i = 0; i < frames; ++i) {
    const auto t0 = Clock::now();
    const std::clock_t c0 = std::clock();
    f();
    cpu.push_back(1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
    wall.push_back(1e3 * seconds_since(t0));
  }
  return {narrate::percentile(wall, 0.5), narrate::percentile(cpu, 0.5)};
}

void print_times(const char* what, const FrameTime& t) {
  std::printf("    %-36s %7.1f ms per frame (%6.1f ms processor)\n", what, t.wall_ms, t.cpu_ms);
}

// Folds bytes into a running FNV-1a 64 checksum.
void fold(std::uint64_t& h, const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  h ^= narrate::fnv1a64(std::span<const std::uint8_t>(p, n));
  h *= 0x100000001b3ull;
}

void fold(std::uint64_t& h, const narrate::sim::RgbdFrame& f) {
  fold(h, f.color.pixels.data(), f.color.pixels.size());
  fold(h, f.depth.metres.data(), f.depth.metres.size() * sizeof(float));
}

void fold(std::uint64_t& h, const narrate::sim::SensorImages& s) {
  fold(h, s.color.pixels.data(), s.color.pixels.size());
  fold(h, s.depth_mm.data(), s.depth_mm.size() * sizeof(std::uint16_t));
}

// The images of both perception cameras of every task's seed-1 scene (and the viewer's), each
// way the renderer makes them, as one checksum.
std::uint64_t image_checksum() {
  std::uint64_t h = 0xcbf29ce484222325ull;
  const narrate::sim::Renderer renderer;
  for (Task task : {Task::Stack, Task::Pyramid, Task::CookSteak, Task::Clean}) {
    for (int seed : {1, 2}) {
      const narrate::sim::SceneSpec scene = narrate::sim::make_scene(task, seed);
      narrate::sim::World w = narrate::sim::build_world(scene);
      const auto shapes = w.visuals();
      const std::vector<narrate::sim::Camera> cams{scene.camera("front"), scene.camera("side")};
      for (const auto& f : renderer.render_views(shapes, cams, {2, 1})) fold(h, f);
      for (const auto& d : renderer.render_depths(shapes, cams))
        fold(h, d.metres.data(), d.metres.size() * sizeof(float));
      for (const auto& s : narrate::sim::render_sensors(renderer, shapes, cams, 7, 3)) fold(h, s);
      fold(h, renderer.render(shapes, scene.camera("viewer")));
      const auto c = renderer.render_color(shapes, scene.camera("viewer"), 3);
      fold(h, c.pixels.data(), c.pixels.size());
    }
  }
  return h;
}

void render_figures(int frames) {
  const narrate::sim::SceneSpec scene = narrate::sim::make_scene(Task::Stack, 1);
  narrate::sim::World w = narrate::sim::build_world(scene);
  const narrate::sim::Renderer renderer;
  const auto shapes = w.visuals();
  for (const char* cam : {"front", "viewer"}) {
    const narrate::sim::Camera& camera = scene.camera(cam);
    const FrameTime t = median_ms(frames, [&] { renderer.render(shapes, camera); });
    std::printf("  render 640x480 RGB-D, %-6s camera:    %7.1f ms per frame  (target <= 30)\n", cam,
                t.wall_ms);
  }
  const std::vector<narrate::sim::Camera> cams{scene.camera("front"), scene.camera("side")};
  std::vector<int> supersample;
  for (const auto& c : cams)
    supersample.push_back(narrate::sim::sensor_model_for(c.name).color.supersample);
  std::printf("  both perception cameras (front, side), medians of %d frames:\n", frames);
  print_times("render_views (colour 2x at edges, depth):",
              median_ms(frames, [&] { renderer.render_views(shapes, cams, supersample); }));
  print_times("render_depths (depth alone):",
              median_ms(frames, [&] { renderer.render_depths(shapes, cams); }));
  const auto ideal = renderer.render_views(shapes, cams, supersample);
  const narrate::sim::SensorModel model = narrate::sim::sensor_model_for("front");
  std::uint64_t frame = 0;
  print_times("apply_sensor_noise, one camera:", median_ms(frames, [&] {
                narrate::sim::apply_sensor_noise(ideal[0], model, 1, frame++);
              }));
  print_times("render_sensors (all of the above):", median_ms(frames, [&] {
                narrate::sim::render_sensors(renderer, shapes, cams, 1, frame++);
              }));
  std::printf("  image checksum: %016llx\n", static_cast<unsigned long long>(image_checksum()));
}

}  // namespace

int main(int argc, char** argv) {
  double sim_seconds = 10.0;
  int frames = 30;
  bool render_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--render-only") render_only = true;
    if (i + 1 >= argc) continue;
    if (a == "--seconds") sim_seconds = std::atof(argv[i + 1]);
    if (a == "--frames") frames = std::atoi(argv[i + 1]);
  }
  if (!render_only) {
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
  }
  std::printf("renderer benchmark (Stack scene, seed 1)\n");
  render_figures(frames);
  return 0;
}
