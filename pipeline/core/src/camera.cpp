#include "narrate/core/camera.hpp"

#include <cmath>

#include "narrate/core/error.hpp"

namespace narrate {

namespace {

// Square pixels, principal point at the image centre (pixel centres at integer coordinates).
PinholeIntrinsics centred(int width, int height, double focal, const char* where) {
  PinholeIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = focal;
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  k.validate(where);
  return k;
}

}  // namespace

PinholeIntrinsics PinholeIntrinsics::from_fov(int width, int height, double horizontal_fov) {
  return centred(width, height, 0.5 * width / std::tan(0.5 * horizontal_fov), "from_fov");
}

PinholeIntrinsics PinholeIntrinsics::from_vertical_fov(int width, int height, double vertical_fov) {
  return centred(width, height, 0.5 * height / std::tan(0.5 * vertical_fov), "from_vertical_fov");
}

PinholeIntrinsics PinholeIntrinsics::scaled(int new_width, int new_height) const {
  PinholeIntrinsics k = *this;
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  k.width = new_width;
  k.height = new_height;
  k.fx *= sx;
  k.fy *= sy;
  // Pixel centres sit at integer coordinates: scale about the image corner, not the origin.
  k.cx = (cx + 0.5) * sx - 0.5;
  k.cy = (cy + 0.5) * sy - 0.5;
  return k;
}

void PinholeIntrinsics::validate(const std::string& where) const {
  auto fail = [&](const std::string& what) { throw InputError(where + ": " + what); };
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    fail("image size must be within 1..16384, found " + std::to_string(width) + "x" +
         std::to_string(height));
  if (!(std::isfinite(fx) && fx > 0.0 && std::isfinite(fy) && fy > 0.0))
    fail("focal lengths must be finite and > 0");
  if (!(std::isfinite(cx) && std::isfinite(cy))) fail("principal point must be finite");
}

PinholeCamera PinholeCamera::look_at(std::string name, const PinholeIntrinsics& intrinsics,
                                     const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                     const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-9) x = z.cross(Eigen::Vector3d::UnitX());  // looking along `up`
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);  // image rows go "down"
  PinholeCamera cam;
  cam.name = std::move(name);
  cam.intrinsics = intrinsics;
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  cam.world_from_camera.linear() = r;
  cam.world_from_camera.translation() = eye;
  return cam;
}

PinholeCamera PinholeCamera::resized(int width, int height) const {
  PinholeCamera c = *this;
  c.intrinsics = intrinsics.scaled(width, height);
  return c;
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d p = world_from_camera.inverse() * world;
  if (p.z() <= 1e-9) return std::nullopt;
  return Eigen::Vector2d(intrinsics.fx * p.x() / p.z() + intrinsics.cx,
                         intrinsics.fy * p.y() / p.z() + intrinsics.cy);
}

Eigen::Vector3d PinholeCamera::unproject(double u, double v, double depth) const {
  const Eigen::Vector3d p((u - intrinsics.cx) / intrinsics.fx * depth,
                          (v - intrinsics.cy) / intrinsics.fy * depth, depth);
  return world_from_camera * p;
}

}  // namespace narrate
