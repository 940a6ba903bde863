// Objects without markers from their depth clusters: the class by colour and size, then the
// object frame from a fit of the class's shape. A block (sponge, steak): the principal axes of
// its top face give the yaw, the middle of the top face's extent along them the centre. A pan:
// the rim (an annulus of known radii) gives the centre, the points beyond the rim (the handles)
// the yaw.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "estimator_parts.hpp"

namespace narrate::perception::detail {
namespace {

constexpr double kPi = std::numbers::pi;

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

// Chromaticity (r, g) / (r + g + b) and brightness: the renderer's light scales a colour, which
// leaves its chromaticity alone.
Eigen::Vector2d chroma(const Eigen::Vector3d& c) {
  const double s = c.sum();
  return s > 1e-6 ? Eigen::Vector2d(c.x() / s, c.y() / s) : Eigen::Vector2d(1.0 / 3, 1.0 / 3);
}

bool colour_matches(const Eigen::Vector3f& seen, const Eigen::Vector3d& base) {
  const Eigen::Vector3d s = seen.cast<double>();
  const double ratio = s.sum() / std::max(1e-6, base.sum());
  if (ratio < 0.25 || ratio > 1.4) return false;
  // Dark surfaces carry more relative noise (2 of 255 on a value of 30): a wider tolerance.
  const double tol = 0.045 + 0.002 / std::max(0.05, s.sum() / 3.0);
  return (chroma(s) - chroma(base)).norm() < tol;
}

// Principal axis of xy points: the angle of the major axis, rad.
double principal_angle(const std::vector<Eigen::Vector2d>& pts, const Eigen::Vector2d& mean) {
  Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
  for (const auto& p : pts) c += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(c);
  const Eigen::Vector2d major = eig.eigenvectors().col(1);
  return std::atan2(major.y(), major.x());
}

struct Footprint {
  Eigen::Vector2d centre;
  double angle = 0.0;
  double major = 0.0, minor = 0.0;
};

// Extent of xy points along their principal axes (2 % .. 98 % to ignore stray points).
Footprint footprint(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Footprint f;
  f.angle = principal_angle(pts, mean);
  const Eigen::Vector2d a(std::cos(f.angle), std::sin(f.angle)), b(-a.y(), a.x());
  std::vector<double> pa, pb;
  for (const auto& p : pts) {
    pa.push_back((p - mean).dot(a));
    pb.push_back((p - mean).dot(b));
  }
  const double a0 = percentile(pa, 0.02), a1 = percentile(pa, 0.98);
  const double b0 = percentile(pb, 0.02), b1 = percentile(pb, 0.98);
  f.major = a1 - a0;
  f.minor = b1 - b0;
  f.centre = mean + 0.5 * (a0 + a1) * a + 0.5 * (b0 + b1) * b;
  return f;
}

// A cluster is of a model when at least this fraction of its points has one of its colours.
constexpr double kMinColourFraction = 0.4;

// The fraction of the points whose colour is one of the model's.
double colour_fraction(const std::vector<ColoredPoint>& points, const ObjectModel& m) {
  if (points.empty()) return 0.0;
  const auto matches = std::count_if(points.begin(), points.end(), [&](const ColoredPoint& p) {
    return std::any_of(m.colours.begin(), m.colours.end(),
                       [&](const Eigen::Vector3d& c) { return colour_matches(p.rgb, c); });
  });
  return static_cast<double>(matches) / static_cast<double>(points.size());
}

bool within(double measured, double expected, double low, double high, double slack) {
  return measured >= low * expected - slack && measured <= high * expected + slack;
}

// Signed distance of a point to a box of half extents h, centre x.head<3>() and yaw x(3):
// negative inside.
double box_distance(const Eigen::Vector3d& p, const Eigen::Vector4d& x, const Eigen::Vector3d& h) {
  const double c = std::cos(x(3)), s = std::sin(x(3));
  const Eigen::Vector3d d = p - x.head<3>();
  const Eigen::Vector3d q(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  const Eigen::Vector3d e = q.cwiseAbs() - h;
  return e.cwiseMax(0.0).norm() + std::min(e.maxCoeff(), 0.0);
}

// Block: the box of the model's size whose surface the points lie on (Gauss-Newton on the
// signed distances; depth noise scatters points to both sides of a surface, so the fit is not
// pulled towards the camera as extents and centroids are). Starts from the principal axes and
// the middle of its top face.
ClusterObservation fit_block(const ObjectModel& m, const std::vector<ColoredPoint>& cl,
                             double top) {
  std::vector<Eigen::Vector2d> face, all;
  std::vector<double> zs;
  for (const auto& p : cl) {
    all.push_back(p.p.head<2>());
    if (p.height > top - 0.004) {
      face.push_back(p.p.head<2>());
      zs.push_back(p.p.z());
    }
  }
  const std::vector<Eigen::Vector2d>& start = face.size() >= 8 ? face : all;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : start) mean += p;
  mean /= static_cast<double>(start.size());
  const double angle = principal_angle(start, mean);
  const Eigen::Vector3d h(m.length / 2, m.width / 2, m.height / 2);
  // The box's x is the object's: its longer side when length >= width.
  Eigen::Vector4d x(mean.x(), mean.y(), percentile(zs, 0.5) - h.z(),
                    m.length >= m.width ? angle : angle - kPi / 2);
  const double steps[4] = {1e-5, 1e-5, 1e-5, 1e-4};
  double rms = 0.0;
  for (int iter = 0; iter < 15; ++iter) {
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Identity() * 1e-9;
    Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
    double sq = 0.0;
    int n = 0;
    for (const auto& p : cl) {
      const double r = box_distance(p.p, x, h);
      if (std::abs(r) > 0.015) continue;  // not this box's surface
      Eigen::Vector4d j;
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector4d xp = x;
        xp(k) += steps[k];
        j(k) = (box_distance(p.p, xp, h) - r) / steps[k];
      }
      jtj += j * j.transpose();
      jtr += j * r;
      sq += r * r;
      ++n;
    }
    rms = std::sqrt(sq / std::max(1, n));
    Eigen::Vector4d step = -jtj.ldlt().solve(jtr);
    if (!step.allFinite()) break;
    // Small steps: a few points on one face leave directions free that a full step would fly off.
    const double scale = std::min({1.0, 0.01 / std::max(1e-12, step.head<3>().norm()),
                                   0.2 / std::max(1e-12, std::abs(step(3)))});
    x += scale * step;
    if (step.head<3>().norm() < 1e-6 && std::abs(step(3)) < 1e-5) break;
  }
  ClusterObservation o;
  // A fit that wandered off the points it started from did not find the box.
  const Eigen::Vector2d drift = x.head<2>() - mean;
  if (drift.norm() > std::max(m.length, m.width)) {
    x.head<2>() = mean;
    rms = std::numeric_limits<double>::infinity();
  }
  o.yaw = wrap_yaw(x(3), m.symmetry);
  const Eigen::Vector2d xy = x.head<2>() + Eigen::Rotation2Dd(x(3)) * m.frame_offset;
  o.position = Eigen::Vector3d(xy.x(), xy.y(), x(2) - h.z() + m.frame_height);
  const Footprint f = footprint(all);
  o.extent = Eigen::Vector3d(f.major, f.minor, top);
  o.residual_m = rms;
  return o;
}

// Pan: the centre from its wall, the yaw from its handles. Each wall point is on the outer
// surface where that faces the camera and on the inner surface on the far side, and its distance
// from the axis is fitted to that surface's radius (both signs of the depth noise count, so the
// fit is not pulled towards the camera); the top of the rim, which could be either, is left out.
ClusterObservation fit_pan(const ObjectModel& m, const std::vector<ColoredPoint>& cl, double top,
                           const Eigen::Vector3d& eye) {
  std::vector<Eigen::Vector2d> wall;
  std::vector<double> ring_z;
  for (const auto& p : cl) {
    if (p.height > top - 0.003) ring_z.push_back(p.p.z());
    // The upper wall, above the handles (whose tops lie lower than the rim).
    if (p.height > top - 0.008 && p.height < top - 0.0025) wall.push_back(p.p.head<2>());
  }
  if (wall.size() < 10)
    for (const auto& p : cl)
      if (p.height > top - 0.012) wall.push_back(p.p.head<2>());
  // Start: the algebraic circle fit (Kasa).
  Eigen::MatrixXd a(wall.size(), 3);
  Eigen::VectorXd b(wall.size());
  for (std::size_t i = 0; i < wall.size(); ++i) {
    a(i, 0) = 2 * wall[i].x();
    a(i, 1) = 2 * wall[i].y();
    a(i, 2) = 1.0;
    b(i) = wall[i].squaredNorm();
  }
  const Eigen::Vector3d s = a.colPivHouseholderQr().solve(b);
  Eigen::Vector2d c(s(0), s(1));
  const double outer = m.rim_radius, inner = m.rim_inner_radius;
  const Eigen::Vector2d e = eye.head<2>();
  double rms = 0.0;
  for (int iter = 0; iter < 30; ++iter) {
    Eigen::Matrix2d jtj = Eigen::Matrix2d::Identity() * 1e-9;
    Eigen::Vector2d jtr = Eigen::Vector2d::Zero();
    double sq = 0.0;
    int n = 0;
    // Points far from the wall (the handles' roots, another object) do not pull; the bound
    // tightens as the fit settles, so a start pulled off by them still finds the wall.
    const double cutoff = iter < 10 ? 0.04 : iter < 20 ? 0.02 : 0.01;
    for (const auto& p : wall) {
      const Eigen::Vector2d d = p - c;
      const double rho = d.norm();
      if (rho < 1e-6) continue;
      const bool faces_camera = d.dot(e - p) > 0.0;
      const double r = rho - (faces_camera ? outer : inner);
      if (std::abs(r) > cutoff) continue;
      const Eigen::Vector2d j = -d / rho;
      jtj += j * j.transpose();
      jtr += j * r;
      sq += r * r;
      ++n;
    }
    rms = std::sqrt(sq / std::max(1, n));
    const Eigen::Vector2d step = -jtj.ldlt().solve(jtr);
    if (!step.allFinite()) break;
    c += step.norm() > 0.01 ? step * (0.01 / step.norm()) : step;
    if (step.norm() < 1e-7 && iter >= 20) break;
  }
  ClusterObservation o;
  // Handles: the points beyond the rim. The yaw is their mean direction from the fitted centre
  // (taken over the handles' symmetry), over their top faces only: the side face a camera also
  // sees would pull it sideways. The direction from the centre has a long lever; the principal
  // axis of a handle cut short (by the image border, by what stands in front of it) has none.
  std::vector<Eigen::Vector2d> all;
  std::vector<double> handle_heights;
  for (const auto& p : cl) {
    all.push_back(p.p.head<2>());
    if ((p.p.head<2>() - c).norm() >= outer + 0.015) handle_heights.push_back(p.height);
  }
  const double handle_top = percentile(handle_heights, 0.95);
  const int k = std::max(1, m.symmetry);
  Eigen::Vector2d radial = Eigen::Vector2d::Zero();
  for (const auto& p : cl) {
    const Eigen::Vector2d d = p.p.head<2>() - c;
    if (d.norm() < outer + 0.015 || p.height < handle_top - 0.005) continue;
    const double a = k * std::atan2(d.y(), d.x());
    radial += Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  // A few stray points beyond the rim are not a handle.
  o.yaw_observed = handle_heights.size() >= 10;
  if (o.yaw_observed) {
    const double handle = m.handle_angles.empty() ? 0.0 : m.handle_angles.front();
    o.yaw = wrap_yaw(std::atan2(radial.y(), radial.x()) / k - handle, m.symmetry);
  }
  const double rim_top = ring_z.empty() ? top : percentile(ring_z, 0.5);
  o.position = Eigen::Vector3d(c.x(), c.y(), rim_top - (m.height - m.frame_height));
  const Footprint f = footprint(all);
  o.extent = Eigen::Vector3d(f.major, f.minor, top);
  o.residual_m = rms;
  return o;
}

}  // namespace

const ObjectModel* classify_cluster(const std::vector<ColoredPoint>& cluster,
                                    const std::vector<ObjectModel>& models) {
  if (cluster.size() < 8) return nullptr;
  std::vector<double> heights;
  std::vector<Eigen::Vector2d> xy;
  for (const auto& p : cluster) {
    heights.push_back(p.height);
    xy.push_back(p.p.head<2>());
  }
  const double top = percentile(heights, 0.98);
  const Footprint f = footprint(xy);
  const ObjectModel* best = nullptr;
  double best_fraction = 0.0;
  for (const ObjectModel& m : models) {
    const double major = std::max(m.length, m.width), minor = std::min(m.length, m.width);
    // Size: views and occlusion can only hide parts of an object, so the lower bounds are loose.
    if (!within(top, m.height, 0.6, 1.3, 0.008)) continue;
    if (!within(f.major, major, 0.3, 1.25, 0.015)) continue;
    if (!within(f.minor, minor, 0.2, 1.35, 0.015)) continue;
    const double fraction = colour_fraction(cluster, m);
    if (fraction > best_fraction) {
      best_fraction = fraction;
      best = &m;
    }
  }
  return best && best_fraction >= kMinColourFraction ? best : nullptr;
}

bool is_pan_piece(const std::vector<ColoredPoint>& piece, const std::vector<ColoredPoint>& body,
                  const ObjectModel& pan, double gap_m) {
  if (pan.shape != ObjectShape::Pan || piece.empty() || body.empty()) return false;
  for (const auto& p : piece)
    if (p.height > pan.height + 0.008) return false;
  if (colour_fraction(piece, pan) < kMinColourFraction) return false;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& p : body) centre += p.p.head<2>();
  centre /= static_cast<double>(body.size());
  const double reach = std::max(pan.length, pan.width);
  double gap = std::numeric_limits<double>::infinity();
  for (const auto& p : piece) {
    if ((p.p.head<2>() - centre).norm() > reach) return false;
    for (const auto& q : body) gap = std::min(gap, (p.p - q.p).squaredNorm());
  }
  return std::sqrt(gap) <= gap_m;
}

ClusterObservation fit_cluster(const std::vector<ColoredPoint>& cluster, const ObjectModel& model,
                               const std::string& camera, const Eigen::Vector3d& eye) {
  std::vector<double> heights;
  for (const auto& p : cluster) heights.push_back(p.height);
  const double top = percentile(heights, 0.98);
  ClusterObservation o = model.shape == ObjectShape::Pan ? fit_pan(model, cluster, top, eye)
                                                         : fit_block(model, cluster, top);
  o.camera = camera;
  o.object = model.name;
  o.points.reserve(cluster.size());
  for (const auto& p : cluster) o.points.push_back(p.p);
  return o;
}

std::optional<ObjectEstimate> fuse_clusters(const ObjectModel& model,
                                            const std::vector<const ClusterObservation*>& seen,
                                            const std::map<std::string, double>& stamps) {
  // A view whose shape fit left the points more than 6 mm off the model's surface (a failed
  // fit, an object hidden but for a sliver) is not used.
  std::vector<const ClusterObservation*> use;
  for (const auto* o : seen)
    if (o->residual_m <= 0.006) use.push_back(o);
  if (use.empty()) return std::nullopt;
  // A full view is worth more than any number of partial ones.
  const bool any_full = std::any_of(use.begin(), use.end(), [](auto* o) { return !o->partial; });
  if (any_full) std::erase_if(use, [](auto* o) { return o->partial; });
  // Every view's estimate is checked against the others: one that lies more than 15 mm from the
  // median of the views is an outlier. With two views that disagree, the one with more points
  // is kept.
  if (use.size() >= 2) {
    Eigen::Vector3d median;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> v;
      for (const auto* o : use) v.push_back(o->position(a));
      median(a) = percentile(v, 0.5);
    }
    std::vector<const ClusterObservation*> kept;
    for (const auto* o : use)
      if ((o->position - median).norm() <= 0.015) kept.push_back(o);
    if (kept.empty() || (use.size() == 2 && kept.size() < 2)) {
      const auto* most = *std::max_element(
          use.begin(), use.end(),
          [](const auto* x, const auto* y) { return x->points.size() < y->points.size(); });
      const bool agree = use.size() == 2 && (use[0]->position - use[1]->position).norm() <= 0.015;
      kept = agree ? use : std::vector<const ClusterObservation*>{most};
    }
    use = kept;
  }
  ObjectEstimate e;
  e.name = model.name;
  e.source = EstimateSource::Depth;
  e.symmetry = std::max(1, model.symmetry);
  e.size = model.size;
  e.used = static_cast<int>(use.size());
  e.partial = !any_full;
  e.rejected = static_cast<int>(seen.size() - use.size());
  double weight = 0.0, sx = 0.0, sy = 0.0, residual = 0.0;
  std::size_t points = 0;
  for (const auto* o : use) {
    const double w = static_cast<double>(o->points.size());
    e.position += w * o->position;
    weight += w;
    if (o->yaw_observed) {
      sx += w * std::cos(e.symmetry * o->yaw);
      sy += w * std::sin(e.symmetry * o->yaw);
    }
    residual = std::max(residual, o->residual_m);
    points += o->points.size();
    if (std::find(e.cameras.begin(), e.cameras.end(), o->camera) == e.cameras.end())
      e.cameras.push_back(o->camera);
    const auto s = stamps.find(o->camera);
    if (s != stamps.end()) e.stamp = std::max(e.stamp, s->second);
  }
  std::sort(e.cameras.begin(), e.cameras.end());
  e.position /= weight;
  e.yaw_observed =
      std::any_of(use.begin(), use.end(), [](const auto* o) { return o->yaw_observed; });
  e.yaw = e.yaw_observed ? wrap_yaw(std::atan2(sy, sx) / e.symmetry, e.symmetry) : 0.0;
  e.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(e.yaw, Eigen::Vector3d::UnitZ()));
  // Confidence: more points, a tighter fit.
  e.confidence = (1.0 - std::exp(-static_cast<double>(points) / 150.0)) *
                 std::min(1.0, 0.003 / std::max(1e-9, residual)) * (e.yaw_observed ? 1.0 : 0.5);
  return e;
}

}  // namespace narrate::perception::detail
