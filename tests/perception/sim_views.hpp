#pragma once
// Perception test scenes: a task scene rendered by the simulated cameras with their noise, and
// the cameras' true poses as calibrations (for tests of estimation, not of calibration).

#include <string>
#include <vector>

#include "narrate/perception/sim_cell.hpp"
#include "narrate/sim/render.hpp"

namespace narrate::perception::testing {

/// A camera calibration holding the simulator's true pose.
inline CameraCalibration true_calibration(const sim::SceneSpec& scene, const std::string& camera) {
  CameraCalibration c;
  c.camera = camera;
  c.info = CameraInfo::from(scene.camera(camera).intrinsics);
  c.world_from_camera = scene.camera(camera).world_from_camera;
  c.board = "none (the simulator's pose)";
  c.date = utc_now_iso8601();
  return c;
}

/// A scene, its cell description and one noisy frame per camera.
struct View {
  sim::SceneSpec scene;
  CellDescription cell;
  std::vector<CameraFrame> frames;
};

/// Renders `scene` (its world as built, at rest) from the front and side cameras.
inline View view_of(const sim::SceneSpec& scene, std::uint64_t noise_seed = 1) {
  View v;
  v.scene = scene;
  v.cell = cell_from_scene(scene);
  const sim::World world = sim::build_world(scene);
  const auto shapes = world.visuals();
  const sim::Renderer renderer;
  for (const char* cam : {"front", "side"})
    v.frames.push_back(capture(renderer, shapes, scene.camera(cam), noise_seed, 0, 0.5));
  return v;
}

/// An estimator with the view's cameras at their true poses.
inline SceneEstimator estimator_for(const View& v) {
  SceneEstimator e(v.cell);
  for (const auto& f : v.frames) e.add_camera(true_calibration(v.scene, f.camera));
  return e;
}

}  // namespace narrate::perception::testing
