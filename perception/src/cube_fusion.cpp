// Cubes from their markers: every marker's PnP pose (and its mirror solution) is a hypothesis
// of the cube's pose; the hypothesis under which most markers reproject within the inlier bound
// wins, and the cube pose is refined by Levenberg-Marquardt on the reprojection error of every
// corner of the agreeing markers, in every camera at once. A marker printed on every face
// ("any") is matched to the face and quarter turn that fit best, so the cube's yaw is known
// modulo 90 degrees, which is all a cube with the same marker on every side face shows.

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "estimator_parts.hpp"

namespace narrate::perception::detail {
namespace {

constexpr std::array<Face, 6> kFaces{Face::PlusX,  Face::MinusX, Face::PlusY,
                                     Face::MinusY, Face::PlusZ,  Face::MinusZ};

// How an observed marker is matched to the model: which face, and which model corner the
// detector's first corner is.
struct Assignment {
  Face face = Face::PlusZ;
  int shift = 0;
  double rms_px = std::numeric_limits<double>::infinity();
};

Eigen::Isometry3d exp_se3(const Eigen::Matrix<double, 6, 1>& d) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = d.head<3>();
  const double angle = w.norm();
  if (angle > 1e-12) t.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  t.translation() = d.tail<3>();
  return t;
}

// RMS corner distance, pixels, of a marker under a cube pose and an assignment; the residuals
// go to `out` (8 values) when given.
double reprojection(const MarkerObservation& o, const CameraView& view,
                    const Eigen::Isometry3d& world_from_object, Face face, int shift,
                    double* out = nullptr) {
  const Eigen::Isometry3d camera_from_marker =
      view.world_from_camera.inverse() * world_from_object * object_from_marker(face, o.entry.edge);
  const auto model = marker_corner_points(o.entry.marker_length);
  const PinholeIntrinsics& k = view.intrinsics;
  double sum = 0.0;
  for (int c = 0; c < 4; ++c) {
    const Eigen::Vector3d p = camera_from_marker * model[(c + shift) % 4];
    if (p.z() <= 1e-6) return std::numeric_limits<double>::infinity();
    const double du = k.fx * p.x() / p.z() + k.cx - o.corners.corners[c].x();
    const double dv = k.fy * p.y() / p.z() + k.cy - o.corners.corners[c].y();
    if (out) {
      out[2 * c] = du;
      out[2 * c + 1] = dv;
    }
    sum += du * du + dv * dv;
  }
  return std::sqrt(sum / 4.0);
}

// The marker's best face and quarter turn under a cube pose. A face turned away from the camera
// cannot show its marker, so only faces facing the camera are tried.
Assignment assign(const MarkerObservation& o, const CameraView& view,
                  const Eigen::Isometry3d& world_from_object) {
  Assignment best;
  const Eigen::Vector3d eye = view.world_from_camera.translation();
  auto consider = [&](Face f, int shift) {
    const Eigen::Isometry3d w = world_from_object * object_from_marker(f, o.entry.edge);
    if ((eye - w.translation()).dot(w.linear().col(2)) <= 0.0) return;
    const double e = reprojection(o, view, world_from_object, f, shift);
    if (e < best.rms_px) best = {f, shift, e};
  };
  if (o.entry.face == Face::Any) {
    for (Face f : kFaces)
      for (int s = 0; s < 4; ++s) consider(f, s);
  } else {
    consider(o.entry.face, 0);
  }
  return best;
}

// Distances of a marker's depth points to its face's plane under a cube pose, weighted to
// pixels by the expected errors (options); into `out`.
void depth_residuals(const MarkerObservation& o, const CameraView& view,
                     const Eigen::Isometry3d& world_from_object, Face face,
                     const EstimatorOptions& opt, double* out) {
  const Eigen::Isometry3d camera_from_marker =
      view.world_from_camera.inverse() * world_from_object * object_from_marker(face, o.entry.edge);
  const Eigen::Vector3d n = camera_from_marker.linear().col(2);
  const Eigen::Vector3d q = camera_from_marker.translation();
  for (std::size_t i = 0; i < o.face_points.size(); ++i) {
    const Eigen::Vector3d& p = o.face_points[i];
    const double sigma = 2.0 * (opt.depth_sigma_base_m + opt.depth_sigma_quadratic * p.z() * p.z());
    out[i] = n.dot(p - q) * opt.corner_sigma_px / sigma;
  }
}

// How a pose changes with a step of the fit's parameters: a twist applied on the right (6), or,
// for an upright cube, a yaw about world z and a translation (4).
Eigen::Isometry3d step_pose(const Eigen::Isometry3d& pose, const Eigen::VectorXd& d) {
  if (d.size() == 6) return pose * exp_se3(d);
  const double yaw = std::atan2(pose.linear()(1, 0), pose.linear()(0, 0)) + d(0);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = pose.translation() + d.tail<3>();
  return t;
}

// Levenberg-Marquardt on the cube pose, the markers' assignments fixed: every corner's
// reprojection error and every face depth point's plane distance. `dof` 6, or 4 for a cube
// kept upright.
Eigen::Isometry3d refine(const std::vector<const MarkerObservation*>& obs,
                         const std::vector<Assignment>& assignment,
                         const std::map<std::string, CameraView>& views,
                         const EstimatorOptions& opt, Eigen::Isometry3d pose, int dof) {
  std::vector<int> offset;
  int n = 0;
  for (const MarkerObservation* o : obs) {
    offset.push_back(n);
    n += 8 + static_cast<int>(o->face_points.size());
  }
  auto residuals = [&](const Eigen::Isometry3d& t, Eigen::VectorXd& r) {
    r.resize(n);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const CameraView& v = views.at(obs[i]->camera);
      reprojection(*obs[i], v, t, assignment[i].face, assignment[i].shift, r.data() + offset[i]);
      depth_residuals(*obs[i], v, t, assignment[i].face, opt, r.data() + offset[i] + 8);
    }
    return r.allFinite() ? r.squaredNorm() : std::numeric_limits<double>::infinity();
  };
  if (dof == 4) pose = step_pose(pose, Eigen::VectorXd::Zero(4));
  Eigen::VectorXd r, r2;
  double cost = residuals(pose, r);
  double lambda = 1e-3;
  Eigen::MatrixXd jac(n, dof);
  for (int iter = 0; iter < 30 && std::isfinite(cost); ++iter) {
    for (int j = 0; j < dof; ++j) {
      Eigen::VectorXd d = Eigen::VectorXd::Zero(dof);
      const bool angular = dof == 6 ? j < 3 : j == 0;
      const double h = angular ? 1e-6 : 1e-7;
      d(j) = h;
      residuals(step_pose(pose, d), r2);
      jac.col(j) = (r2 - r) / h;
    }
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd jtr = jac.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() *= 1.0 + lambda;
      const Eigen::VectorXd step = -a.ldlt().solve(jtr);
      const Eigen::Isometry3d candidate = step_pose(pose, step);
      const double c = residuals(candidate, r2);
      if (c < cost) {
        const bool converged = cost - c < 1e-10 * (1.0 + cost);
        pose = candidate;
        r = r2;
        cost = c;
        lambda = std::max(1e-7, lambda * 0.3);
        improved = true;
        if (converged) return pose;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return pose;
}

}  // namespace

Eigen::Isometry3d object_from_marker_observation(const MarkerEntry& entry,
                                                 const Eigen::Isometry3d& world_from_marker) {
  if (entry.face != Face::Any)
    return world_from_marker * object_from_marker(entry.face, entry.edge).inverse();
  Eigen::Isometry3d best = Eigen::Isometry3d::Identity();
  double best_up = -2.0;
  for (Face f : kFaces) {
    const Eigen::Isometry3d w = world_from_marker * object_from_marker(f, entry.edge).inverse();
    const double up = w.linear()(2, 2);
    if (up > best_up) {
      best_up = up;
      best = w;
    }
  }
  return best;
}

std::optional<CubeFit> fuse_cube(const std::vector<const MarkerObservation*>& seen,
                                 const std::map<std::string, CameraView>& views,
                                 const EstimatorOptions& options) {
  if (seen.empty()) return std::nullopt;
  // Hypotheses: each marker's pose and its mirror solution.
  std::vector<Eigen::Isometry3d> hypotheses;
  for (const MarkerObservation* o : seen) {
    const CameraView& v = views.at(o->camera);
    hypotheses.push_back(o->world_from_object);
    if (o->pose.alternative)
      hypotheses.push_back(
          object_from_marker_observation(o->entry, v.world_from_camera * *o->pose.alternative));
  }
  // The hypothesis most markers agree with (ties: the smaller summed error).
  const double bound = options.marker_inlier_px;
  int best_count = -1;
  double best_sum = 0.0;
  Eigen::Isometry3d best = hypotheses.front();
  for (const Eigen::Isometry3d& h : hypotheses) {
    int count = 0;
    double sum = 0.0;
    for (const MarkerObservation* o : seen) {
      const double e = assign(*o, views.at(o->camera), h).rms_px;
      if (e < 4.0 * bound) {
        ++count;
        sum += std::min(e, bound);
      }
    }
    if (count > best_count || (count == best_count && sum < best_sum)) {
      best_count = count;
      best_sum = sum;
      best = h;
    }
  }
  if (best_count <= 0) return std::nullopt;
  // Refine on the agreeing markers (loosely: a marker's single PnP pose is far less precise than
  // the joint fit), dropping the worst one until every marker left fits within the bound (one
  // marker matched to the wrong face would otherwise pull the fit off all of them), then again
  // with the assignments and inliers the refined pose gives.
  Eigen::Isometry3d pose = best;
  std::vector<const MarkerObservation*> inliers;
  std::vector<Assignment> assignment;
  for (const MarkerObservation* o : seen) {
    const Assignment a = assign(*o, views.at(o->camera), best);
    if (a.rms_px < 4.0 * bound) {
      inliers.push_back(o);
      assignment.push_back(a);
    }
  }
  while (true) {
    pose = refine(inliers, assignment, views, options, best, 6);
    std::size_t worst = 0;
    double worst_px = -1.0;
    for (std::size_t i = 0; i < inliers.size(); ++i) {
      const double e = assign(*inliers[i], views.at(inliers[i]->camera), pose).rms_px;
      if (e > worst_px) {
        worst_px = e;
        worst = i;
      }
    }
    if (worst_px < bound || inliers.size() == 1) break;
    inliers.erase(inliers.begin() + static_cast<std::ptrdiff_t>(worst));
    assignment.erase(assignment.begin() + static_cast<std::ptrdiff_t>(worst));
  }
  for (int round = 0; round < 2; ++round) {
    inliers.clear();
    assignment.clear();
    for (const MarkerObservation* o : seen) {
      const Assignment a = assign(*o, views.at(o->camera), pose);
      if (a.rms_px < bound) {
        inliers.push_back(o);
        assignment.push_back(a);
      }
    }
    if (inliers.empty()) return std::nullopt;
    pose = refine(inliers, assignment, views, options, pose, 6);
  }
  // A cube that rests (on the table, on another cube) or hangs from a top grasp stands upright:
  // when the free fit is within upright_tilt_deg of it, the fit is repeated with only yaw and
  // position free, which the small markers' tilt noise then no longer disturbs.
  const double tilt =
      std::acos(std::clamp(pose.linear()(2, 2), -1.0, 1.0)) * 180.0 / 3.14159265358979;
  if (tilt < options.upright_tilt_deg) pose = refine(inliers, assignment, views, options, pose, 4);
  CubeFit fit;
  fit.world_from_object = pose;
  double sum = 0.0;
  for (const MarkerObservation* o : seen) {
    const Assignment a = assign(*o, views.at(o->camera), pose);
    if (a.rms_px < bound) {
      ++fit.used;
      sum += a.rms_px * a.rms_px;
      if (std::find(fit.cameras.begin(), fit.cameras.end(), o->camera) == fit.cameras.end())
        fit.cameras.push_back(o->camera);
    } else {
      ++fit.rejected;
    }
  }
  if (fit.used == 0) return std::nullopt;
  fit.rms_px = std::sqrt(sum / fit.used);
  std::sort(fit.cameras.begin(), fit.cameras.end());
  return fit;
}

}  // namespace narrate::perception::detail
