// The simulated cell for perception: frames from the renderer and the sensor model, the cell
// description from the scene's objects, the board on its table.

#include "narrate/perception/sim_cell.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "narrate/core/error.hpp"
#include "narrate/sim/render.hpp"

namespace narrate::perception {
namespace {

using sim::ObjectSpec;
using sim::Shape;
using sim::ShapeKind;

// Axis-aligned box of a part in its object's frame.
Eigen::AlignedBox3d part_box(const sim::ObjectPart& part) {
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  switch (part.shape.kind) {
    case ShapeKind::Box:
      half = part.shape.size / 2;
      break;
    case ShapeKind::Cylinder:
      half = Eigen::Vector3d(part.shape.radius, part.shape.radius, part.shape.length / 2);
      break;
    case ShapeKind::Sphere:
      half = Eigen::Vector3d::Constant(part.shape.radius);
      break;
    case ShapeKind::Mesh: {
      Eigen::AlignedBox3d b;
      if (part.shape.mesh)
        for (const auto& v : part.shape.mesh->vertices)
          b.extend(part.pose * Eigen::Vector3d(v.cwiseProduct(part.shape.scale)));
      return b;
    }
  }
  Eigen::AlignedBox3d b;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner((c & 1 ? 1 : -1) * half.x(), (c & 2 ? 1 : -1) * half.y(),
                                 (c & 4 ? 1 : -1) * half.z());
    b.extend(part.pose * corner);
  }
  return b;
}

Eigen::AlignedBox3d object_box(const ObjectSpec& o) {
  Eigen::AlignedBox3d b;
  for (const auto& p : o.parts) b.extend(part_box(p));
  return b;
}

Eigen::AlignedBox3d world_box(const ObjectSpec& o, double margin) {
  Eigen::AlignedBox3d b;
  const Eigen::AlignedBox3d local = object_box(o);
  for (int c = 0; c < 8; ++c)
    b.extend(o.pose * local.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
  b.min().array() -= margin;
  b.max().array() += margin;
  return b;
}

bool has_marker(const ObjectSpec& o) {
  return std::any_of(o.parts.begin(), o.parts.end(),
                     [](const auto& p) { return p.appearance.marker_id >= 0; });
}

ObjectModel model_of(const ObjectSpec& o, const sim::SceneGeometry& g) {
  ObjectModel m;
  m.name = o.name;
  m.size = o.size;
  const Eigen::AlignedBox3d b = object_box(o);
  m.length = b.sizes().x();
  m.width = b.sizes().y();
  m.height = b.sizes().z();
  m.frame_height = -b.min().z();
  m.frame_offset = -b.center().head<2>();
  for (const auto& p : o.parts) {
    const Eigen::Vector3d c(p.appearance.colour.r, p.appearance.colour.g, p.appearance.colour.b);
    if (std::none_of(m.colours.begin(), m.colours.end(),
                     [&](const Eigen::Vector3d& x) { return (x - c).norm() < 1e-6; }))
      m.colours.push_back(c);
  }
  const bool disc = std::any_of(o.parts.begin(), o.parts.end(),
                                [](const auto& p) { return p.shape.kind == ShapeKind::Cylinder; });
  for (const auto& f : o.frames) {
    ObjectFrameModel fm;
    fm.name = f.name;
    fm.object_from_frame = f.pose.isometry();
    fm.size = f.size;
    m.frames.push_back(fm);
  }
  if (disc && g.pan_outer_radius > 0.0) {
    // A pan: the wall's radii from the scene geometry, the handles from its grasp frames.
    m.shape = ObjectShape::Pan;
    m.rim_radius = g.pan_outer_radius;
    m.rim_inner_radius = g.pan_inner_radius;
    m.frame_offset = Eigen::Vector2d::Zero();
    for (const auto& f : o.frames)
      m.handle_angles.push_back(std::atan2(f.pose.position.y(), f.pose.position.x()));
    m.symmetry = std::max<int>(1, static_cast<int>(m.handle_angles.size()));
  } else {
    m.shape = ObjectShape::Block;
    m.symmetry = 2;
  }
  return m;
}

}  // namespace

CameraFrame to_camera_frame(const sim::SensorImages& s, double stamp) {
  CameraFrame f;
  f.camera = s.camera.name;
  f.stamp = stamp;
  f.info = CameraInfo::from(s.camera.intrinsics);
  f.color.width = s.color.width;
  f.color.height = s.color.height;
  f.color.encoding = "rgb8";
  f.color.step = 3 * s.color.width;
  f.color.data = s.color.pixels;
  f.depth.width = s.width;
  f.depth.height = s.height;
  f.depth.encoding = "16UC1";
  f.depth.data = s.depth_mm;
  return f;
}

CameraFrame capture(const sim::Renderer& renderer, const std::vector<sim::VisualShape>& shapes,
                    const sim::Camera& camera, std::uint64_t seed, std::uint64_t frame_index,
                    double stamp) {
  return to_camera_frame(sim::render_sensor(renderer, shapes, camera,
                                            sim::sensor_model_for(camera.name), seed, frame_index),
                         stamp);
}

std::vector<CameraFrame> capture_posed(const sim::SceneSpec& scene, const sim::Renderer& renderer,
                                       const std::vector<std::string>& cameras,
                                       const std::vector<sim::RobotPosture>& postures,
                                       const std::vector<ObjectState>& objects, std::uint64_t seed,
                                       std::uint64_t frame_index, double stamp) {
  std::vector<sim::Camera> views;
  for (const auto& name : cameras) views.push_back(scene.camera(name));
  std::vector<CameraFrame> frames;
  for (const auto& images : sim::render_sensors(
           renderer, sim::posed_visuals(scene, postures, objects), views, seed, frame_index))
    frames.push_back(to_camera_frame(images, stamp));
  return frames;
}

std::vector<std::string> marker_map_mismatches(const sim::SceneSpec& scene, const MarkerMap& map) {
  std::vector<std::string> out;
  const double fraction = sim::marker_side_fraction();
  for (const auto& o : scene.objects)
    for (const auto& p : o.parts) {
      const int id = p.appearance.marker_id;
      if (id < 0 || p.shape.kind != ShapeKind::Box) continue;
      const MarkerEntry* e = map.find(id);
      if (o.fixed()) continue;
      if (!e) {
        out.push_back(o.name + " carries marker " + std::to_string(id) + ", which the map lacks");
        continue;
      }
      if (e->object != o.name)
        out.push_back("marker " + std::to_string(id) + " is on " + o.name + " but the map says " +
                      e->object);
      const double edge = p.shape.size.x();
      if (std::abs(e->edge - edge) > 1e-6 || std::abs(e->marker_length - fraction * edge) > 1e-6)
        out.push_back("marker " + std::to_string(id) + " on " + o.name + ": printed " +
                      std::to_string(fraction * edge) + " m on a " + std::to_string(edge) +
                      " m face, the map says " + std::to_string(e->marker_length) + " m on " +
                      std::to_string(e->edge) + " m");
    }
  return out;
}

CellDescription cell_from_scene(const sim::SceneSpec& scene, const MarkerMap& markers) {
  CellDescription cell;
  cell.markers = markers;
  for (const ObjectSpec& o : scene.objects) {
    if (o.name == "table") {
      // The table top's extent; objects stand up to 0.3 m above it.
      Eigen::AlignedBox3d top;
      for (const auto& p : o.parts)
        if (p.name == "top") top.extend(part_box(p));
      if (!top.isEmpty())
        cell.workspace = Eigen::AlignedBox3d(Eigen::Vector3d(top.min().x(), top.min().y(), -0.05),
                                             Eigen::Vector3d(top.max().x(), top.max().y(), 0.3));
      continue;
    }
    if (o.fixed()) {
      Fixture f;
      f.name = o.name;
      f.world_from_fixture = o.pose.isometry();
      f.size = o.size;
      f.box = world_box(o, 0.005);
      f.top = world_box(o, 0.0).max().z();
      cell.fixtures.push_back(f);
      for (const auto& fr : o.frames) {
        Fixture ff;
        ff.name = o.name + "_" + fr.name;
        ff.world_from_fixture = (o.pose * fr.pose).isometry();
        ff.size = fr.size;
        cell.fixtures.push_back(ff);
      }
      continue;
    }
    if (has_marker(o)) continue;  // found by its markers
    cell.objects.push_back(model_of(o, scene.geometry));
  }
  return cell;
}

namespace {

DescribedObject described(const std::string& name, double size, const ObjectGeometry& geometry,
                          const std::string& parent, const sim::Pose* fixed_pose, int symmetry) {
  DescribedObject d;
  d.state.name = name;
  d.state.size = size;
  d.state.geometry = geometry;
  d.state.parent = parent;
  d.fixed = fixed_pose != nullptr;
  d.symmetry = symmetry;
  if (fixed_pose) {
    d.state.position = fixed_pose->position;
    d.state.psi = fixed_pose->yaw();
    const auto& q = fixed_pose->orientation;
    d.state.orientation = Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
  }
  return d;
}

}  // namespace

std::vector<DescribedObject> described_objects(const sim::SceneSpec& scene,
                                               const CellDescription& cell) {
  std::vector<DescribedObject> out;
  for (const ObjectSpec& o : scene.objects) {
    const int symmetry = o.fixed() ? 1 : yaw_symmetry(cell, o.name);
    out.push_back(described(o.name, o.size > 0.0 ? o.size : 0.01, o.geometry, "",
                            o.fixed() ? &o.pose : nullptr, symmetry));
    for (const auto& f : o.frames) {
      const sim::Pose at = o.pose * f.pose;
      out.push_back(described(o.name + "_" + f.name, f.size, f.geometry, o.name,
                              o.fixed() ? &at : nullptr, symmetry));
    }
  }
  return out;
}

std::vector<sim::MarkerTile> board_tiles(const CalibrationBoard& board) {
  std::vector<sim::MarkerTile> tiles;
  const double edge = board.marker_length / sim::marker_side_fraction();
  for (int id = board.first_id; id < board.first_id + board.marker_count(); ++id) {
    sim::MarkerTile t;
    t.id = id;
    t.pose = sim::Pose::from(board.world_from_marker(id));
    t.edge = edge;
    t.thickness = std::max(board.thickness, 1e-4);
    tiles.push_back(t);
  }
  return tiles;
}

sim::SceneSpec calibration_scene(const sim::SceneSpec& scene, const CalibrationBoard& board) {
  sim::SceneSpec s = scene;
  s.objects.clear();
  for (const auto& o : scene.objects)
    if (o.fixed()) s.objects.push_back(o);
  s.objects.push_back(sim::marker_board(board.name, board_tiles(board)));
  return s;
}

CameraCalibration calibrate_scene_camera(const sim::SceneSpec& scene, const std::string& camera,
                                         const CalibrationBoard& board, int frames,
                                         std::uint64_t seed) {
  if (frames < 1) throw InputError("calibration: frames must be >= 1");
  const sim::Camera& cam = scene.camera(camera);
  const sim::World world = sim::build_world(calibration_scene(scene, board));
  const auto shapes = world.visuals();
  const sim::Renderer renderer;
  // One render: the scene does not move between the frames, only the sensor noise changes.
  const sim::SensorModel model = sim::sensor_model_for(camera);
  const sim::RgbdFrame ideal = sim::render_ideal(renderer, shapes, cam, model);
  std::vector<CameraFrame> views;
  for (int i = 0; i < frames; ++i)
    views.push_back(to_camera_frame(
        sim::apply_sensor_noise(ideal, model, seed, 1000 + static_cast<std::uint64_t>(i)), 0.0));
  return calibrate_camera(views, board);
}

PoseError pose_error(const Eigen::Isometry3d& estimated, const Eigen::Isometry3d& truth) {
  PoseError e;
  e.position_m = (estimated.translation() - truth.translation()).norm();
  e.rotation_rad = Eigen::AngleAxisd(estimated.linear().transpose() * truth.linear()).angle();
  return e;
}

int yaw_symmetry(const CellDescription& cell, const std::string& object) {
  for (const auto& m : cell.objects)
    if (m.name == object) return std::max(1, m.symmetry);
  for (const auto& e : cell.markers.entries())
    if (e.object == object) return e.face == Face::Any ? 4 : 1;
  return 1;
}

}  // namespace narrate::perception
