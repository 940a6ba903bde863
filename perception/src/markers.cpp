// ArUco detection and square-marker PnP through OpenCV (aruco contrib module, calib3d).

#include "narrate/perception/markers.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "narrate/core/error.hpp"

namespace narrate::perception {
namespace {

Eigen::Isometry3d to_isometry(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) t.linear()(i, j) = r.at<double>(i, j);
    t.translation()(i) = tvec.at<double>(i);
  }
  return t;
}

}  // namespace

struct MarkerDetector::Impl {
  cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  explicit Impl(int window) {
    auto& p = params;
    // The cube markers are 20-30 px wide at 640x480: small corner windows, so the refinement
    // stays on the marker's own border.
    p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    p->cornerRefinementWinSize = window;
    p->cornerRefinementMaxIterations = 50;
    p->cornerRefinementMinAccuracy = 0.01;
    p->minMarkerPerimeterRate = 0.02;
  }
};

MarkerDetector::MarkerDetector(int corner_window_px)
    : impl_(std::make_unique<Impl>(std::max(1, corner_window_px))) {}
MarkerDetector::~MarkerDetector() = default;
MarkerDetector::MarkerDetector(MarkerDetector&&) noexcept = default;
MarkerDetector& MarkerDetector::operator=(MarkerDetector&&) noexcept = default;

std::vector<MarkerCorners> MarkerDetector::detect(const ColorImage& image) const {
  const int step = image.step > 0 ? image.step : 3 * image.width;
  if (image.width <= 0 || image.height <= 0 ||
      image.data.size() < static_cast<std::size_t>(step) * image.height)
    throw InputError("marker detection: the colour image is empty or shorter than its size");
  const cv::Mat colour(image.height, image.width, CV_8UC3,
                       const_cast<std::uint8_t*>(image.data.data()), static_cast<size_t>(step));
  // A local grey image, not a member: detect() is const and runs on several cameras at once.
  cv::Mat gray;
  cv::cvtColor(colour, gray, image.encoding == "bgr8" ? cv::COLOR_BGR2GRAY : cv::COLOR_RGB2GRAY);
  std::vector<std::vector<cv::Point2f>> corners, rejected;
  std::vector<int> ids;
  cv::aruco::detectMarkers(gray, impl_->dictionary, corners, ids, impl_->params, rejected);
  std::vector<MarkerCorners> out;
  out.reserve(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    MarkerCorners m;
    m.id = ids[i];
    for (int k = 0; k < 4; ++k) m.corners[k] = Eigen::Vector2d(corners[i][k].x, corners[i][k].y);
    out.push_back(m);
  }
  return out;
}

std::array<Eigen::Vector3d, 4> marker_corner_points(double l) {
  const double h = l / 2;
  return {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0),
          Eigen::Vector3d(-h, -h, 0)};
}

std::optional<MarkerPose> square_marker_pose(const MarkerCorners& m, const PinholeIntrinsics& k,
                                             double marker_length) {
  if (!(marker_length > 0.0)) return std::nullopt;
  std::vector<cv::Point3d> object;
  for (const auto& p : marker_corner_points(marker_length))
    object.emplace_back(p.x(), p.y(), p.z());
  std::vector<cv::Point2d> image;
  for (const auto& c : m.corners) image.emplace_back(c.x(), c.y());
  const cv::Matx33d camera(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat errors;
  int n = 0;
  try {
    n = cv::solvePnPGeneric(object, image, camera, cv::noArray(), rvecs, tvecs, false,
                            cv::SOLVEPNP_IPPE_SQUARE, cv::noArray(), cv::noArray(), errors);
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
  if (n < 1) return std::nullopt;
  MarkerPose pose;
  pose.camera_from_marker = to_isometry(rvecs[0], tvecs[0]);
  pose.reprojection_px = errors.at<double>(0);
  if (n > 1) {
    pose.alternative = to_isometry(rvecs[1], tvecs[1]);
    pose.alternative_reprojection_px = errors.at<double>(1);
  }
  if (!pose.camera_from_marker.matrix().allFinite() ||
      pose.camera_from_marker.translation().z() <= 0)
    return std::nullopt;
  return pose;
}

}  // namespace narrate::perception
