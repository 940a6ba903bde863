#pragma once
// The six task scenes of the benchmark (DESIGN §4): robots, objects and cameras, with placements
// drawn from a seed.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/core/tasks.hpp"
#include "narrate/sim/camera.hpp"
#include "narrate/sim/world.hpp"

namespace narrate::sim {

// The task catalogue is core's; the scenes' code names it as sim:: too.
using narrate::default_query;
using narrate::is_dual_arm;
using narrate::parse_task;
using narrate::Task;
using narrate::task_name;
using narrate::task_names;

/// One arm of a scene.
struct RobotPlacement {
  std::string name;  ///< "panda" (single-arm tasks), "left" / "right" (two arms)
  RobotSpec spec;
  Pose base;
  std::vector<double> q0;
};

/// Dimensions the judges need, fixed per task (metres).
struct SceneGeometry {
  double cube_edge = 0.04;
  double pan_inner_radius = 0.0;  ///< inside of the wall
  double pan_outer_radius = 0.0;  ///< outside of the rim
  double pan_wall_height = 0.0;   ///< from the pan frame (underside of the base)
  double pan_base_thickness = 0.0;
  Vec3 sink_inner_half = Vec3::Zero();  ///< basin half extents; the basin frame is its opening
  double sink_depth = 0.0;
  double burner_radius = 0.0;
};

/// Everything needed to build a task's world.
struct SceneSpec {
  Task task = Task::Stack;
  std::uint64_t seed = 0;
  std::vector<RobotPlacement> robots;
  std::vector<ObjectSpec> objects;  ///< fixtures (table, sink, stove) and movable objects
  std::vector<Camera> cameras;      ///< "viewer" (for people), "front", "side", "top"
  SceneGeometry geometry;
  double time_limit = 60.0;  ///< sim seconds before an episode is ended
  std::string query;         ///< the paper's query

  const ObjectSpec* object(std::string_view name) const;
  /// Throws InputError listing the cameras when absent.
  const Camera& camera(std::string_view name) const;
};

/// The scene of a task; placements jittered by a few centimetres (and a little yaw) from the
/// seed, without overlaps. The same task and seed give the same scene on every machine. `robot`:
/// the arm model (robot_spec; every arm of a two-arm task), at the same bases whichever it is;
/// a one-arm cell's robot is named after it. Throws InputError for an unknown model.
SceneSpec make_scene(Task task, std::uint64_t seed, const std::string& robot = "panda");

/// One square tile of a marker board: a thin white box whose top face carries ArUco marker `id`
/// (DICT_4X4_50, over the middle marker_side_fraction() of the face, its up direction the
/// tile's +y).
struct MarkerTile {
  int id = 0;
  Pose pose;  ///< centre of the top face, in the board's parent frame (world for a fixture)
  double edge = 0.0;
  double thickness = 0.002;
};

/// A fixture made of marker tiles, drawn only (it never collides): e.g. a calibration board
/// lying on the table where a person on the real cell would put it. Throws InputError for a
/// tile without size.
ObjectSpec marker_board(const std::string& name, const std::vector<MarkerTile>& tiles);

/// A world holding the scene (robots at their initial postures, grippers open).
World build_world(const SceneSpec& scene, const WorldOptions& options = {});

}  // namespace narrate::sim
