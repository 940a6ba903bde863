// The estimator: per-frame observation (markers, depth clusters) and the fusion of the latest
// observations of every camera into one scene estimate.

#include "narrate/perception/scene_estimator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>

#include "estimator_parts.hpp"
#include "narrate/core/error.hpp"
#include "narrate/core/parallel.hpp"

namespace narrate::perception {
namespace {

constexpr double kPi = std::numbers::pi;

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The calibration's intrinsics must be the frame's: a camera that changed its mode or focus
// would otherwise be read with the wrong optics.
void check_same_optics(const std::string& camera, const PinholeIntrinsics& frame,
                       const PinholeIntrinsics& calibrated) {
  auto differ = [&](const char* field, double a, double b) {
    if (std::abs(a - b) > 1e-6 * std::max(1.0, std::abs(b)))
      throw InputError("camera '" + camera + "': camera_info." + field + " is " + number_text(a) +
                       " but the calibration has " + number_text(b));
  };
  differ("width", frame.width, calibrated.width);
  differ("height", frame.height, calibrated.height);
  differ("k[0] (fx)", frame.fx, calibrated.fx);
  differ("k[4] (fy)", frame.fy, calibrated.fy);
  differ("k[2] (cx)", frame.cx, calibrated.cx);
  differ("k[5] (cy)", frame.cy, calibrated.cy);
}

// The same body with its axis nearest the vertical as z (a cyclic relabelling of the axes).
Eigen::Matrix3d upright_axes(const Eigen::Matrix3d& r) {
  int k = 2;
  for (int j = 0; j < 2; ++j)
    if (std::abs(r(2, j)) > std::abs(r(2, k))) k = j;
  if (k == 2) return r;
  Eigen::Matrix3d relabel = Eigen::Matrix3d::Zero();  // columns: the new axes in the old ones
  for (int c = 0; c < 3; ++c) relabel((k + 1 + c) % 3, c) = 1.0;
  return r * relabel;
}

// A cube's rotation with its axis nearest the vertical as z and its yaw brought into (-45, 45]
// degrees by quarter turns about that z (a cube with the same marker on every side looks the
// same after one).
Eigen::Matrix3d canonical_cube_rotation(const Eigen::Matrix3d& full, int symmetry) {
  if (symmetry <= 1) return full;
  const Eigen::Matrix3d r = upright_axes(full);
  const double step = 2 * kPi / symmetry;
  Eigen::Matrix3d best = r;
  double best_abs = 1e9;
  for (int k = 0; k < symmetry; ++k) {
    const Eigen::Matrix3d c =
        r * Eigen::AngleAxisd(k * step, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const double yaw = std::atan2(c(1, 0), c(0, 0));
    if (std::abs(yaw) < best_abs) {
      best_abs = std::abs(yaw);
      best = c;
    }
  }
  return best;
}

}  // namespace

std::string source_name(EstimateSource source) {
  switch (source) {
    case EstimateSource::Markers:
      return "markers";
    case EstimateSource::Depth:
      return "depth";
    case EstimateSource::CellDescription:
      return "cell description";
  }
  return "?";
}

double wrap_yaw(double yaw, int symmetry) {
  const double period = 2 * kPi / std::max(1, symmetry);
  double y = std::fmod(yaw, period);
  if (y <= -period / 2) y += period;
  if (y > period / 2) y -= period;
  return y;
}

double yaw_error(double a, double b, int symmetry) { return std::abs(wrap_yaw(a - b, symmetry)); }

double cube_yaw(const Eigen::Matrix3d& world_from_body) {
  const Eigen::Matrix3d r = upright_axes(world_from_body);
  return wrap_yaw(std::atan2(r(1, 0), r(0, 0)), 4);
}

const ObjectEstimate* SceneEstimate::find(const std::string& name) const {
  for (const auto& o : objects)
    if (o.name == name) return &o;
  return nullptr;
}

SceneState SceneEstimate::to_scene_state() const {
  SceneState s;
  s.t = stamp;
  for (const auto& o : objects) {
    ObjectState os;
    os.name = o.name;
    os.position = o.position;
    os.size = o.size;
    os.psi = o.yaw;
    os.orientation =
        Eigen::Vector4d(o.orientation.x(), o.orientation.y(), o.orientation.z(), o.orientation.w());
    s.objects.push_back(os);
  }
  return s;
}

struct SceneEstimator::Impl {
  CellDescription cell;
  EstimatorOptions options;
  MarkerDetector detector;
  std::map<std::string, CameraCalibration> calibrations;
  std::map<std::string, detail::CameraView> views;
  EstimatorStats stats;

  const detail::CameraView& view_of(const CameraFrame& f, const PinholeIntrinsics& k) const {
    const auto it = views.find(f.camera);
    if (it == views.end()) {
      std::string known;
      for (const auto& [name, v] : views) known += (known.empty() ? "" : ", ") + name;
      throw InputError("camera '" + f.camera + "': not calibrated (calibrated cameras: " +
                       (known.empty() ? std::string("none") : known) + ")");
    }
    check_same_optics(f.camera, k, it->second.intrinsics);
    return it->second;
  }

  // Depth points on a grid over the marker's inner 60 % (away from the face's edges, where the
  // sensor drops depth), camera frame.
  std::vector<Eigen::Vector3d> face_depth(const CameraFrame& f, const PinholeIntrinsics& k,
                                          const MarkerCorners& m) const {
    std::vector<Eigen::Vector3d> out;
    const int n = std::max(1, options.face_depth_samples);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double a = n == 1 ? 0.5 : 0.2 + 0.6 * i / (n - 1);
        const double b = n == 1 ? 0.5 : 0.2 + 0.6 * j / (n - 1);
        const Eigen::Vector2d px = (1 - a) * (1 - b) * m.corners[0] + a * (1 - b) * m.corners[1] +
                                   a * b * m.corners[2] + (1 - a) * b * m.corners[3];
        const int u = static_cast<int>(std::lround(px.x())),
                  v = static_cast<int>(std::lround(px.y()));
        if (u < 0 || v < 0 || u >= f.depth.width || v >= f.depth.height) continue;
        const std::uint16_t mm = f.depth.data[static_cast<std::size_t>(v) * f.depth.width + u];
        if (mm == 0) continue;
        const double z = 0.001 * mm;
        out.emplace_back((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
      }
    return out;
  }

  void tally(const FrameObservations& o) {
    stats.unknown_markers += o.unknown_markers;
    if (!o.calibration_warning.empty()) ++stats.calibration_warnings;
  }

  // One frame's markers (from `f`) and clusters (from `depth`'s depth), timed.
  FrameObservations look(const CameraFrame& f, const CameraFrame& depth,
                         const detail::CameraView& view) const {
    FrameObservations out;
    out.camera = f.camera;
    out.stamp = f.stamp;
    auto t0 = std::chrono::steady_clock::now();
    observe_markers(f, view, out);
    out.marker_ms = ms_since(t0);
    t0 = std::chrono::steady_clock::now();
    observe_depth(depth, view, out);
    out.depth_ms = ms_since(t0);
    return out;
  }

  void observe_markers(const CameraFrame& f, const detail::CameraView& view,
                       FrameObservations& out) const {
    out.detections = detector.detect(f.color);
    for (const MarkerCorners& m : out.detections) {
      const MarkerEntry* entry = cell.markers.find(m.id);
      if (!entry) {
        ++out.unknown_markers;
        continue;
      }
      const auto pose = square_marker_pose(m, view.intrinsics, entry->marker_length);
      if (!pose || pose->camera_from_marker.translation().norm() > options.max_marker_distance_m)
        continue;
      MarkerObservation o;
      o.camera = f.camera;
      o.corners = m;
      o.entry = *entry;
      o.pose = *pose;
      o.world_from_object = detail::object_from_marker_observation(
          *entry, view.world_from_camera * pose->camera_from_marker);
      if (f.has_depth()) o.face_points = face_depth(f, view.intrinsics, m);
      out.markers.push_back(o);
    }
  }

  void observe_depth(const CameraFrame& f, const detail::CameraView& view,
                     FrameObservations& out) const {
    PinholeCamera camera;
    camera.name = f.camera;
    camera.intrinsics = view.intrinsics;
    camera.world_from_camera = view.world_from_camera;
    detail::DepthSegments seg = detail::segment_depth(f, camera, cell, options);
    out.table_plane = seg.plane;
    if (seg.plane) out.calibration_warning = check_table(*seg.plane, f.camera);
    // Classify, then merge the clusters of one class that lie within the object's size of each
    // other (a pan whose low base drops below the plane threshold falls into its near and far
    // walls), and fit each merged cluster.
    std::vector<std::pair<const ObjectModel*, std::vector<detail::ColoredPoint>>> found;
    std::vector<const std::vector<detail::ColoredPoint>*> unclassified;
    for (auto& cluster : seg.clusters) {
      stand_on_fixtures(cluster);
      const ObjectModel* m = detail::classify_cluster(cluster, cell.objects);
      if (!m) {
        unclassified.push_back(&cluster);
        continue;
      }
      const Eigen::Vector3d c = centroid(cluster);
      bool merged = false;
      for (auto& [model, points] : found)
        if (model == m && (centroid(points) - c).head<2>().norm() < std::max(m->length, m->width)) {
          points.insert(points.end(), cluster.begin(), cluster.end());
          merged = true;
          break;
        }
      if (!merged) found.emplace_back(m, cluster);
    }
    join_pan_pieces(unclassified, found);
    for (const auto& [model, points] : found) {
      if (points.size() < static_cast<std::size_t>(options.min_fit_points)) continue;
      out.clusters.push_back(
          detail::fit_cluster(points, *model, f.camera, view.world_from_camera.translation()));
      ClusterObservation& o = out.clusters.back();
      const double major = std::max(model->length, model->width);
      const double minor = std::min(model->length, model->width);
      o.partial =
          model->shape == ObjectShape::Block && (o.extent.x() < options.partial_extent * major ||
                                                 o.extent.y() < options.partial_extent * minor);
    }
  }

  std::string check_table(const Eigen::Vector4d& plane, const std::string& camera) const {
    const double tilt = std::acos(std::clamp(plane.z(), -1.0, 1.0)) * 180.0 / kPi;
    // Height of the plane under the workspace's centre.
    const Eigen::Vector3d c = cell.workspace.center();
    const double z = -(plane.x() * c.x() + plane.y() * c.y() + plane.w()) / plane.z();
    if (std::abs(z - cell.table_height) <= options.table_check_m && tilt <= options.table_check_deg)
      return "";
    return "camera '" + camera + "' sees the table at z = " + number_text(z) + " m, tilted " +
           number_text(tilt) +
           " deg, where the cell has it at z = " + number_text(cell.table_height) +
           " m: has the camera moved, or is its calibration of another cell?";
  }

  // Heights are above what an object stands on: a cluster over a fixture's top (a pan on the
  // stove) is measured from that top, not from the table, so that its size still matches.
  void stand_on_fixtures(std::vector<detail::ColoredPoint>& cluster) const {
    const Eigen::Vector3d c = centroid(cluster);
    double base = cell.table_height;
    for (const Fixture& f : cell.fixtures) {
      const bool over = !f.box.isEmpty() && c.z() > f.top &&
                        f.box.contains(Eigen::Vector3d(c.x(), c.y(), f.box.center().z()));
      if (over) base = std::max(base, f.top);
    }
    const double lift = base - cell.table_height;
    if (lift > 0.0)
      for (auto& p : cluster) p.height -= lift;
  }

  // A pan's handle that the missing depth along the rim's edge cut off from its wall is a
  // cluster of its own that no model fits; it goes back to the pan, whose yaw it carries.
  void join_pan_pieces(
      const std::vector<const std::vector<detail::ColoredPoint>*>& pieces,
      std::vector<std::pair<const ObjectModel*, std::vector<detail::ColoredPoint>>>& found) const {
    const double gap = 3.0 * options.cluster_tolerance_m;
    for (const auto* piece : pieces)
      for (auto& [model, points] : found)
        if (detail::is_pan_piece(*piece, points, *model, gap)) {
          points.insert(points.end(), piece->begin(), piece->end());
          break;
        }
  }

  static Eigen::Vector3d centroid(const std::vector<detail::ColoredPoint>& points) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : points) c += p.p;
    return c / static_cast<double>(std::max<std::size_t>(1, points.size()));
  }

  std::optional<ObjectEstimate> cube(const std::string& name,
                                     const std::vector<const MarkerObservation*>& seen,
                                     const std::map<std::string, double>& stamps) const {
    const auto fit = detail::fuse_cube(seen, views, options);
    if (!fit) return std::nullopt;
    ObjectEstimate e;
    e.name = name;
    e.source = EstimateSource::Markers;
    bool any = false;
    for (const auto* o : seen) {
      any = any || o->entry.face == Face::Any;
      e.size = o->entry.edge;
    }
    e.symmetry = any ? 4 : 1;
    const Eigen::Matrix3d r = canonical_cube_rotation(fit->world_from_object.linear(), e.symmetry);
    e.position = fit->world_from_object.translation();
    e.yaw = wrap_yaw(std::atan2(r(1, 0), r(0, 0)), e.symmetry);
    e.orientation = Eigen::Quaterniond(r).normalized();
    e.cameras = fit->cameras;
    e.used = fit->used;
    e.rejected = fit->rejected;
    for (const auto& c : e.cameras) e.stamp = std::max(e.stamp, stamps.at(c));
    // Confidence: more agreeing markers, a smaller reprojection error.
    e.confidence =
        (1.0 - std::exp(-0.5 * fit->used)) * std::min(1.0, 1.0 / std::max(1e-9, fit->rms_px));
    return e;
  }
};

SceneEstimator::SceneEstimator(CellDescription cell, EstimatorOptions options)
    : impl_(std::make_unique<Impl>()) {
  impl_->cell = std::move(cell);
  impl_->options = options;
}
SceneEstimator::~SceneEstimator() = default;
SceneEstimator::SceneEstimator(SceneEstimator&&) noexcept = default;
SceneEstimator& SceneEstimator::operator=(SceneEstimator&&) noexcept = default;

void SceneEstimator::add_camera(const CameraCalibration& c) {
  detail::CameraView v;
  v.intrinsics = c.info.intrinsics("calibration of camera '" + c.camera + "'");
  if (!c.world_from_camera.matrix().allFinite())
    throw InputError("calibration of camera '" + c.camera + "': extrinsics are not finite");
  v.world_from_camera = c.world_from_camera;
  impl_->calibrations[c.camera] = c;
  impl_->views[c.camera] = v;
}

std::vector<std::string> SceneEstimator::cameras() const {
  std::vector<std::string> out;
  for (const auto& [name, c] : impl_->calibrations) out.push_back(name);
  return out;
}

const CellDescription& SceneEstimator::cell() const { return impl_->cell; }
const EstimatorStats& SceneEstimator::stats() const { return impl_->stats; }

FrameObservations SceneEstimator::observe(const CameraFrame& frame) {
  ++impl_->stats.frames;
  const detail::CameraView* view = nullptr;
  try {
    const PinholeIntrinsics k = validate_frame(frame);
    view = &impl_->view_of(frame, k);
  } catch (const InputError& e) {
    ++impl_->stats.rejected_frames;
    impl_->stats.last_rejection = e.what();
    throw;
  }
  FrameObservations out = impl_->look(frame, frame, *view);
  impl_->tally(out);
  return out;
}

std::vector<FrameObservations> SceneEstimator::observe_all(
    const std::vector<CameraFrame>& frames, const std::vector<CameraFrame>& cluster_depth) {
  if (!cluster_depth.empty() && cluster_depth.size() != frames.size())
    throw InputError("observe_all: " + std::to_string(cluster_depth.size()) +
                     " cluster depth frames for " + std::to_string(frames.size()) + " frames");
  std::vector<const CameraFrame*> valid, clusters_from;
  std::vector<const detail::CameraView*> views;
  for (std::size_t n = 0; n < frames.size(); ++n) {
    const CameraFrame& f = frames[n];
    ++impl_->stats.frames;
    try {
      const PinholeIntrinsics k = validate_frame(f);
      const detail::CameraView* view = &impl_->view_of(f, k);
      const CameraFrame* d = cluster_depth.empty() ? &f : &cluster_depth[n];
      if (d->camera != f.camera || d->depth.data.size() != f.depth.data.size())
        throw InputError("camera '" + f.camera +
                         "': its cluster depth is of another camera or size");
      views.push_back(view);
      valid.push_back(&f);
      clusters_from.push_back(d);
    } catch (const InputError& e) {
      ++impl_->stats.rejected_frames;
      impl_->stats.last_rejection = e.what();
    }
  }
  std::vector<FrameObservations> out(valid.size());
  const auto one = [&](std::size_t i) {
    out[i] = impl_->look(*valid[i], *clusters_from[i], *views[i]);
  };
  for_each_on_threads(valid.size(), one);
  for (const auto& o : out) impl_->tally(o);
  return out;
}

SceneEstimate SceneEstimator::fuse(const std::vector<FrameObservations>& observations) const {
  SceneEstimate est;
  std::map<std::string, double> stamps;
  std::map<std::string, std::vector<const MarkerObservation*>> markers;
  std::map<std::string, std::vector<const ClusterObservation*>> clusters;
  for (const auto& f : observations) {
    if (!impl_->views.count(f.camera))
      throw InputError("fuse: observations of camera '" + f.camera + "', which is not calibrated");
    stamps[f.camera] = std::max(stamps[f.camera], f.stamp);
    est.stamp = std::max(est.stamp, f.stamp);
    est.unknown_markers += f.unknown_markers;
    for (const auto& m : f.markers) markers[m.entry.object].push_back(&m);
    // One cluster per object and camera: the largest (a partly hidden object may split).
    std::map<std::string, const ClusterObservation*> largest;
    for (const auto& c : f.clusters) {
      const ClusterObservation*& l = largest[c.object];
      if (!l || c.points.size() > l->points.size()) l = &c;
    }
    for (const auto& [name, c] : largest) clusters[name].push_back(c);
  }
  for (const std::string& name : impl_->cell.markers.objects())
    if (auto e = impl_->cube(name, markers[name], stamps)) est.objects.push_back(std::move(*e));
  for (const ObjectModel& m : impl_->cell.objects) {
    const auto e = detail::fuse_clusters(m, clusters[m.name], stamps);
    if (!e) continue;
    est.objects.push_back(*e);
    Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
    world_from_object.linear() = e->orientation.toRotationMatrix();
    world_from_object.translation() = e->position;
    for (const ObjectFrameModel& f : m.frames) {
      ObjectEstimate fe = *e;
      const Eigen::Isometry3d w = world_from_object * f.object_from_frame;
      fe.name = m.name + "_" + f.name;
      fe.position = w.translation();
      fe.orientation = Eigen::Quaterniond(w.linear()).normalized();
      fe.yaw = std::atan2(w.linear()(1, 0), w.linear()(0, 0));
      fe.symmetry = 1;
      fe.size = f.size;
      est.objects.push_back(fe);
    }
  }
  for (const Fixture& f : impl_->cell.fixtures) {
    ObjectEstimate e;
    e.name = f.name;
    e.source = EstimateSource::CellDescription;
    e.position = f.world_from_fixture.translation();
    const Eigen::Matrix3d r = f.world_from_fixture.linear();
    e.yaw = std::atan2(r(1, 0), r(0, 0));
    e.orientation = Eigen::Quaterniond(r).normalized();
    e.size = f.size;
    e.confidence = 1.0;
    e.stamp = est.stamp;
    est.objects.push_back(e);
  }
  return est;
}

}  // namespace narrate::perception
