// narrate_bench_perception: perception against the truth on noisy simulated frames. Prints the
// calibration error of each camera of both cells, the position and yaw errors of the cubes (from
// markers) and of the pan, sponge and steak (from depth) over many seeds at rest, and the time
// per camera frame (markers + depth). A benchmark that prints figures, not a test.
//
//   narrate_bench_perception [--seeds N] [--first S] [--task T] [--stride K] [--voxel M]
//                            [--detail 1]   (each camera's observations of every scene)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "narrate/perception/sim_cell.hpp"
#include "narrate/sim/render.hpp"

namespace {

using namespace narrate;

constexpr double kDeg = 180.0 / std::numbers::pi;

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))];
}

double max_of(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end());
}

// CPU time of the whole process (OpenCV and PCL may work in threads of their own).
double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

struct Errors {
  std::vector<double> position_mm, yaw_deg;
  int missing = 0;
  std::string worst_position, worst_yaw;  ///< where the maxima were seen (task, seed)
  std::string missing_where;              ///< where objects were not found
  void add(double mm, std::optional<double> deg, const std::string& where) {
    if (position_mm.empty() || mm > max_of(position_mm)) worst_position = where;
    position_mm.push_back(mm);
    if (!deg) return;
    if (yaw_deg.empty() || *deg > max_of(yaw_deg)) worst_yaw = where;
    yaw_deg.push_back(*deg);
  }
};

struct Options {
  int seeds = 50;
  int first = 1;
  std::vector<sim::Task> tasks{sim::Task::Stack, sim::Task::Pyramid, sim::Task::L,
                               sim::Task::Clean, sim::Task::MoveWet, sim::Task::CookSteak};
  bool detail = false;
  perception::EstimatorOptions estimator;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seeds") o.seeds = std::max(1, std::atoi(argv[i + 1]));
    if (a == "--first") o.first = std::max(0, std::atoi(argv[i + 1]));
    if (a == "--stride") o.estimator.depth_stride = std::max(1, std::atoi(argv[i + 1]));
    if (a == "--voxel") o.estimator.voxel_m = std::atof(argv[i + 1]);
    if (a == "--task") o.tasks = {sim::parse_task(argv[i + 1])};
    if (a == "--detail") o.detail = std::atoi(argv[i + 1]) != 0;
  }
  return o;
}

// What each camera saw of a scene, and the estimate against the truth.
void print_detail(const sim::SceneSpec& scene,
                  const std::vector<perception::FrameObservations>& observations,
                  const perception::SceneEstimate& estimate) {
  std::printf("%s seed %llu\n", sim::task_name(scene.task).c_str(),
              static_cast<unsigned long long>(scene.seed));
  for (const auto& f : observations) {
    std::printf("  %s: %zu markers (%zu mapped, %d unknown)\n", f.camera.c_str(),
                f.detections.size(), f.markers.size(), f.unknown_markers);
    for (const auto& c : f.clusters)
      std::printf(
          "    cluster %-8s %4zu points at (%.4f, %.4f, %.4f) yaw %7.2f deg%s, residual %.1f mm\n",
          c.object.empty() ? "(none)" : c.object.c_str(), c.points.size(), c.position.x(),
          c.position.y(), c.position.z(), kDeg * c.yaw, c.yaw_observed ? "" : " (not seen)",
          1000 * c.residual_m);
  }
  for (const auto& o : scene.objects) {
    if (o.fixed()) continue;
    const auto* e = estimate.find(o.name);
    if (!e) {
      std::printf("  %-12s not found\n", o.name.c_str());
      continue;
    }
    std::printf("  %-12s %5.2f mm, yaw %7.2f deg (truth %7.2f), %d used, %d rejected\n",
                o.name.c_str(), 1000 * (e->position - o.pose.position).norm(), kDeg * e->yaw,
                kDeg * o.pose.yaw(), e->used, e->rejected);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = parse(argc, argv);
  const auto& board = perception::default_calibration_board();
  const std::vector<std::string> cameras{"front", "side"};
  std::printf("narrate_bench_perception: seeds %d..%d, depth stride %d, voxel %.1f mm\n\n",
              opt.first, opt.first + opt.seeds - 1, opt.estimator.depth_stride,
              1000 * opt.estimator.voxel_m);

  // Each cell (one arm: the cube and Clean tasks; two arms: Move Wet, Cook Steak) is calibrated
  // once, as a real cell would be; its scenes are then estimated with those calibrations.
  std::map<bool, std::vector<perception::CameraCalibration>> calibration;
  std::printf("calibration (board %s, 10 frames each, against the true camera pose)\n",
              board.name.c_str());
  std::printf("  %-9s %-7s %9s %12s %14s %9s\n", "cell", "camera", "markers", "reproj px",
              "position mm", "rot deg");
  double worst_mm = 0.0, worst_deg = 0.0;
  for (const bool dual : {false, true}) {
    const sim::SceneSpec scene = sim::make_scene(dual ? sim::Task::CookSteak : sim::Task::Stack, 1);
    for (const auto& cam : cameras) {
      const auto c = perception::calibrate_scene_camera(scene, cam, board, 10, 1);
      const auto e =
          perception::pose_error(c.world_from_camera, scene.camera(cam).world_from_camera);
      worst_mm = std::max(worst_mm, 1000 * e.position_m);
      worst_deg = std::max(worst_deg, kDeg * e.rotation_rad);
      std::printf("  %-9s %-7s %9d %12.3f %14.2f %9.3f\n", dual ? "two arms" : "one arm",
                  cam.c_str(), c.markers, c.reprojection_px, 1000 * e.position_m,
                  kDeg * e.rotation_rad);
      calibration[dual].push_back(c);
    }
  }
  std::printf("  worst: %.2f mm, %.3f deg (targets <= 3 mm, <= 0.3 deg)\n\n", worst_mm, worst_deg);

  std::map<std::string, Errors> cubes_by_task;
  Errors cubes, depth_objects;
  std::map<std::string, Errors> by_object;
  std::vector<double> wall_ms, cpu_frame_ms, marker_ms, depth_ms;
  const sim::Renderer renderer;
  for (int seed = opt.first; seed < opt.first + opt.seeds; ++seed) {
    for (const sim::Task task : opt.tasks) {
      const sim::SceneSpec scene = sim::make_scene(task, static_cast<std::uint64_t>(seed));
      const perception::CellDescription cell = perception::cell_from_scene(scene);
      perception::SceneEstimator estimator(cell, opt.estimator);
      for (const auto& c : calibration[sim::is_dual_arm(task)]) estimator.add_camera(c);
      const sim::World world = sim::build_world(scene);
      const auto shapes = world.visuals();
      std::vector<perception::FrameObservations> obs;
      for (const auto& cam : cameras) {
        const perception::CameraFrame f = perception::capture(renderer, shapes, scene.camera(cam),
                                                              static_cast<std::uint64_t>(seed), 0);
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = cpu_ms();
        obs.push_back(estimator.observe(f));
        cpu_frame_ms.push_back(cpu_ms() - c0);
        wall_ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
        marker_ms.push_back(obs.back().marker_ms);
        depth_ms.push_back(obs.back().depth_ms);
      }
      const perception::SceneEstimate est = estimator.fuse(obs);
      if (opt.detail) print_detail(scene, obs, est);
      const std::vector<std::string> marked = cell.markers.objects();
      for (const auto& o : scene.objects) {
        if (o.fixed()) continue;
        const bool cube = std::find(marked.begin(), marked.end(), o.name) != marked.end();
        Errors& group = cube ? cubes : depth_objects;
        Errors& mine = cube ? cubes_by_task[sim::task_name(task)] : by_object[o.name];
        const auto* e = est.find(o.name);
        if (!e) {
          for (Errors* g : {&group, &mine}) {
            ++g->missing;
            g->missing_where +=
                " " + o.name + " (" + sim::task_name(task) + " seed " + std::to_string(seed) + ")";
          }
          continue;
        }
        const double mm = 1000 * (e->position - o.pose.position).norm();
        const double deg = kDeg * perception::yaw_error(e->yaw, o.pose.yaw(),
                                                        perception::yaw_symmetry(cell, o.name));
        const std::string where = sim::task_name(task) + " seed " + std::to_string(seed);
        const std::optional<double> yaw = e->yaw_observed ? std::optional(deg) : std::nullopt;
        for (Errors* g : {&group, &mine}) g->add(mm, yaw, where);
      }
    }
  }

  auto row = [](const char* name, const Errors& e) {
    std::printf("  %-16s %6zu %8d %12.2f %9.2f %9.2f %13.2f %9.2f %9.2f   %s; %s\n", name,
                e.position_mm.size(), e.missing, percentile(e.position_mm, 0.5),
                percentile(e.position_mm, 0.95), max_of(e.position_mm), percentile(e.yaw_deg, 0.5),
                percentile(e.yaw_deg, 0.95), max_of(e.yaw_deg), e.worst_position.c_str(),
                e.worst_yaw.c_str());
  };
  std::printf(
      "objects at rest (%d seeds; cubes: stack, pyramid, l scenes; yaw of cubes modulo 90 "
      "deg, of blocks modulo 180)\n",
      opt.seeds);
  std::printf("  %-16s %6s %8s %12s %9s %9s %13s %9s %9s%s\n", "object", "found", "missing",
              "median mm", "p95 mm", "max mm", "yaw med deg", "yaw p95", "yaw max",
              "  worst position; worst yaw");
  row("cubes (markers)", cubes);
  for (const auto& [task, e] : cubes_by_task) row(("  " + task).c_str(), e);
  row("pan/sponge/steak", depth_objects);
  for (const auto& [name, e] : by_object) row(("  " + name).c_str(), e);
  if (cubes.missing + depth_objects.missing > 0)
    std::printf("  not found:%s%s\n", cubes.missing_where.c_str(),
                depth_objects.missing_where.c_str());
  std::printf(
      "  targets: cubes median <= 2 mm, max <= 6 mm, yaw <= 2 deg; pan/sponge/steak "
      "median <= 5 mm, max <= 15 mm\n\n");
  std::printf("time per camera frame, 640x480, markers + depth (%zu frames)\n", wall_ms.size());
  std::printf(
      "  wall: median %.1f ms, p90 %.1f ms (markers %.1f, depth %.1f ms median); process CPU: "
      "median %.1f ms\n",
      percentile(wall_ms, 0.5), percentile(wall_ms, 0.9), percentile(marker_ms, 0.5),
      percentile(depth_ms, 0.5), percentile(cpu_frame_ms, 0.5));
  std::printf(
      "  target: median <= 30 ms (wall; on a shared machine the process CPU time is the "
      "steadier figure)\n");
  return 0;
}
