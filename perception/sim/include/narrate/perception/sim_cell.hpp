#pragma once
// The simulator as perception's cell: the camera frames its renderer and sensor model give, the
// cell description (marker map, objects without markers, fixtures) read from a task scene, and
// the calibration board placed on its table. What a real cell's camera drivers and a person's
// description provide, for the simulated one.

#include <cstdint>
#include <string>
#include <vector>

#include "narrate/perception/calibration.hpp"
#include "narrate/perception/scene_estimator.hpp"
#include "narrate/perception/scene_tracker.hpp"
#include "narrate/sim/camera_noise.hpp"
#include "narrate/sim/posed_visuals.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::perception {

/// A noisy sensor frame as perception reads it (rgb8, 16UC1, CameraInfo of the intrinsics).
CameraFrame to_camera_frame(const sim::SensorImages& images, double stamp);

/// Renders a camera of the scene's shapes and applies its sensor model (by camera name).
CameraFrame capture(const sim::Renderer& renderer, const std::vector<sim::VisualShape>& shapes,
                    const sim::Camera& camera, std::uint64_t seed, std::uint64_t frame_index,
                    double stamp = 0.0);

/// Each named camera's noisy frame of the scene posed from published state
/// (sim::posed_visuals): what the sim source of a camera participant publishes, and what the
/// one-process run sees, so both see the same pictures.
std::vector<CameraFrame> capture_posed(const sim::SceneSpec& scene, const sim::Renderer& renderer,
                                       const std::vector<std::string>& cameras,
                                       const std::vector<sim::RobotPosture>& postures,
                                       const std::vector<ObjectState>& objects, std::uint64_t seed,
                                       std::uint64_t frame_index, double stamp);

/// Where the marker map and the scene's printed markers disagree (id, object, printed size), one
/// line each; empty when they agree.
std::vector<std::string> marker_map_mismatches(const sim::SceneSpec& scene, const MarkerMap& map);

/// Perception's description of a scene's cell: the marker map, a model of every movable object
/// without markers (colours, footprint and height from its parts, a pan's radii from the scene
/// geometry, its handles from its frames), the fixtures (every fixed object but the table, and
/// its frames) and the workspace (the table top, up to 0.3 m above it).
CellDescription cell_from_scene(const sim::SceneSpec& scene,
                                const MarkerMap& markers = default_marker_map());

/// Every object of the scene as its description gives it, in the order the simulator lists them
/// (each object, then its frames): sizes, geometry and parents, and the poses of the fixtures.
/// The poses of movable objects are left for perception to estimate.
std::vector<DescribedObject> described_objects(const sim::SceneSpec& scene,
                                               const CellDescription& cell);

/// The board's tiles as the simulator draws them (tile edge = marker_length /
/// sim::marker_side_fraction()).
std::vector<sim::MarkerTile> board_tiles(const CalibrationBoard& board);

/// The scene for calibration: its fixtures and robots, the movable objects taken off the table,
/// and the board lying at its documented pose.
sim::SceneSpec calibration_scene(const sim::SceneSpec& scene, const CalibrationBoard& board);

/// Calibrates camera `camera` of the scene from `frames` noisy views of the board (frame indices
/// 1000, 1001, ...: independent of the task frames' noise). Throws CalibrationRefused.
CameraCalibration calibrate_scene_camera(const sim::SceneSpec& scene, const std::string& camera,
                                         const CalibrationBoard& board, int frames,
                                         std::uint64_t seed);

/// Distance between two poses: translation (m) and rotation angle (rad).
struct PoseError {
  double position_m = 0.0;
  double rotation_rad = 0.0;
};
PoseError pose_error(const Eigen::Isometry3d& estimated, const Eigen::Isometry3d& truth);

/// The yaw symmetry an estimate of a scene object is compared with (cubes 4, blocks 2, a pan
/// as many as its handles): from the cell description.
int yaw_symmetry(const CellDescription& cell, const std::string& object);

}  // namespace narrate::perception
