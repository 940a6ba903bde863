// Pictures for people: a frame with what perception saw drawn over it (OpenCV drawing).

#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "cv_images.hpp"
#include "narrate/perception/scene_estimator.hpp"

namespace narrate::perception {
namespace {

// Distinct tints per class, RGB.
const cv::Scalar kTints[] = {{255, 80, 200},  {0, 220, 255}, {255, 255, 0},
                             {120, 255, 120}, {255, 140, 0}, {160, 120, 255}};

std::optional<cv::Point2d> project(const PinholeIntrinsics& k,
                                   const Eigen::Isometry3d& cam_from_world,
                                   const Eigen::Vector3d& world) {
  const Eigen::Vector3d p = cam_from_world * world;
  if (p.z() <= 0.01) return std::nullopt;
  return cv::Point2d(k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy);
}

void draw_frame(cv::Mat& img, const PinholeIntrinsics& k, const Eigen::Isometry3d& cw,
                const ObjectEstimate& e, double axis) {
  const Eigen::Matrix3d r = e.orientation.toRotationMatrix();
  const auto o = project(k, cw, e.position);
  if (!o) return;
  const cv::Scalar colours[] = {{255, 0, 0}, {0, 200, 0}, {0, 0, 255}};
  for (int a = 0; a < 3; ++a)
    if (const auto tip = project(k, cw, e.position + axis * r.col(a)))
      cv::line(img, *o, *tip, colours[a], 2, cv::LINE_AA);
  cv::putText(img, e.name, *o + cv::Point2d(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.4, {255, 255, 255},
              1, cv::LINE_AA);
}

}  // namespace

ColorImage draw_observations(const CameraFrame& frame, const CameraCalibration& calibration,
                             const FrameObservations& obs, const SceneEstimate& estimate) {
  const PinholeIntrinsics k = validate_frame(frame);
  const int step = frame.color.step > 0 ? frame.color.step : 3 * frame.color.width;
  cv::Mat img(frame.color.height, frame.color.width, CV_8UC3);
  for (int y = 0; y < img.rows; ++y)
    std::memcpy(img.ptr(y), &frame.color.data[static_cast<std::size_t>(y) * step], 3 * img.cols);
  if (frame.color.encoding == "bgr8") cv::cvtColor(img, img, cv::COLOR_BGR2RGB);
  const Eigen::Isometry3d cw = calibration.world_from_camera.inverse();

  // Clusters: every point a dot in its class's tint.
  for (std::size_t i = 0; i < obs.clusters.size(); ++i) {
    const cv::Scalar tint = kTints[i % std::size(kTints)];
    for (const auto& p : obs.clusters[i].points)
      if (const auto px = project(k, cw, p)) cv::circle(img, *px, 1, tint, cv::FILLED);
  }
  // Markers: green outline when mapped, red when unknown; the id at the first corner.
  for (const MarkerCorners& m : obs.detections) {
    bool mapped = false;
    for (const auto& o : obs.markers) mapped = mapped || o.corners.id == m.id;
    const cv::Scalar c = mapped ? cv::Scalar(0, 255, 0) : cv::Scalar(255, 0, 0);
    std::vector<cv::Point> poly;
    for (const auto& q : m.corners)
      poly.emplace_back(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())));
    cv::polylines(img, poly, true, c, 1, cv::LINE_AA);
    cv::putText(img, std::to_string(m.id), poly[0] + cv::Point(-4, -3), cv::FONT_HERSHEY_SIMPLEX,
                0.35, c, 1, cv::LINE_AA);
  }
  for (const ObjectEstimate& e : estimate.objects)
    draw_frame(img, k, cw, e, e.source == EstimateSource::CellDescription ? 0.08 : 0.05);

  return detail::to_color_image(img);
}

}  // namespace narrate::perception
