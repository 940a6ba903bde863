// Extrinsic calibration from a board of ArUco markers lying on the table, and calibration files.

#include "narrate/perception/calibration.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <numbers>
#include <sstream>

#include "narrate/core/error.hpp"
#include "narrate/perception/markers.hpp"
#include "yaml_fields.hpp"

namespace narrate::perception {

namespace embedded {
const std::string& calibration_board_yaml();
}

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::setprecision(digits) << v;
  return s.str();
}

// 17 significant digits: a double written and read back is the same double.
template <typename Range>
std::string list(const Range& values, int digits = 17) {
  std::string s = "[";
  bool first = true;
  for (double v : values) {
    s += (first ? "" : ", ") + fixed(v, digits);
    first = false;
  }
  return s + "]";
}

std::vector<double> numbers(const YAML::Node& node, const char* key, std::size_t n,
                            const std::string& where) {
  const YAML::Node v = yaml::field(node, key, where);
  if (!v.IsSequence() || (n > 0 && v.size() != n))
    throw InputError(yaml::at(v, where) + key + ": expected " +
                     (n > 0 ? std::to_string(n) + " numbers" : std::string("a list of numbers")));
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    double d = 0.0;
    try {
      d = v[i].as<double>();
    } catch (const YAML::Exception&) {
      throw InputError(yaml::at(v[i], where) + key + "[" + std::to_string(i) +
                       "]: expected a number");
    }
    if (!std::isfinite(d))
      throw InputError(yaml::at(v[i], where) + key + "[" + std::to_string(i) + "]: must be finite");
    out.push_back(d);
  }
  return out;
}

// A YAML double-quoted string.
std::string quoted(const std::string& text) {
  std::string s = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') s += '\\';
    s += c;
  }
  return s + "\"";
}

}  // namespace

Eigen::Isometry3d CalibrationBoard::world_from_marker(int id) const {
  const int index = id - first_id;
  const int row = index / cols, col = index % cols;
  Eigen::Isometry3d board_from_marker = Eigen::Isometry3d::Identity();
  board_from_marker.translation() = Eigen::Vector3d((col - 0.5 * (cols - 1)) * pitch,
                                                    (0.5 * (rows - 1) - row) * pitch, thickness);
  return world_from_board * board_from_marker;
}

CalibrationBoard parse_calibration_board(const std::string& text, const std::string& where) {
  const YAML::Node root = yaml::load(text, where);
  yaml::only_keys(root, where,
                  {"name", "dictionary", "rows", "cols", "first_id", "marker_length", "pitch",
                   "thickness", "pose", "max_reprojection_px", "min_markers"});
  CalibrationBoard b;
  b.name = yaml::text(root, "name", where);
  if (root["dictionary"] && yaml::text(root, "dictionary", where) != "DICT_4X4_50")
    throw InputError(yaml::at(root["dictionary"], where) + "dictionary: only DICT_4X4_50");
  b.rows = yaml::integer(root, "rows", where);
  b.cols = yaml::integer(root, "cols", where);
  b.first_id = yaml::integer(root, "first_id", where);
  b.marker_length = yaml::number(root, "marker_length", where);
  b.pitch = yaml::number(root, "pitch", where);
  b.thickness = yaml::number(root, "thickness", where);
  b.max_reprojection_px = yaml::number(root, "max_reprojection_px", where);
  b.min_markers = yaml::integer(root, "min_markers", where);
  const YAML::Node pose = yaml::field(root, "pose", where);
  yaml::only_keys(pose, where + ": pose", {"x", "y", "z", "yaw_deg"});
  b.world_from_board = Eigen::Isometry3d::Identity();
  b.world_from_board.translation() =
      Eigen::Vector3d(yaml::number(pose, "x", where), yaml::number(pose, "y", where),
                      yaml::number(pose, "z", where));
  b.world_from_board.linear() =
      Eigen::AngleAxisd(yaml::number(pose, "yaw_deg", where) * kDeg, Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  auto bad = [&](const char* key, const std::string& what) {
    throw InputError(yaml::at(root[key], where) + key + ": " + what);
  };
  if (b.rows < 1 || b.cols < 1) bad("rows", "rows and cols must be >= 1");
  if (b.first_id < 0 || b.first_id + b.rows * b.cols > 50)
    bad("first_id", "the board's ids must lie in DICT_4X4_50 (0-49)");
  if (!(b.marker_length > 0.0)) bad("marker_length", "must be > 0");
  if (!(b.pitch >= b.marker_length)) bad("pitch", "must be >= marker_length");
  if (!(b.thickness >= 0.0)) bad("thickness", "must be >= 0");
  if (!(b.max_reprojection_px > 0.0)) bad("max_reprojection_px", "must be > 0");
  if (b.min_markers < 2 || b.min_markers > b.rows * b.cols)
    bad("min_markers", "must be within 2..rows * cols");
  return b;
}

const CalibrationBoard& default_calibration_board() {
  static const CalibrationBoard board = parse_calibration_board(
      embedded::calibration_board_yaml(), "perception/config/calibration_board.yaml");
  return board;
}

CameraCalibration calibrate_camera(const std::vector<CameraFrame>& frames,
                                   const CalibrationBoard& board) {
  if (frames.empty()) throw InputError("calibration: no frames");
  const PinholeIntrinsics k = validate_frame(frames.front());
  const std::string cam = "camera '" + frames.front().camera + "'";
  // The board markers are seen from 12 to 60 px wide; a 2 px window stays on their corners.
  const MarkerDetector detector(2);
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  int markers = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const PinholeIntrinsics kf = validate_frame(frames[f]);
    if (frames[f].camera != frames.front().camera || kf.width != k.width || kf.fx != k.fx ||
        kf.fy != k.fy || kf.cx != k.cx || kf.cy != k.cy)
      throw InputError("calibration: frame " + std::to_string(f) +
                       " is from another camera or other intrinsics than frame 0");
    int seen = 0;
    for (const MarkerCorners& m : detector.detect(frames[f].color)) {
      if (!board.contains(m.id)) continue;
      ++seen;
      const Eigen::Isometry3d w = board.world_from_marker(m.id);
      const auto corners = marker_corner_points(board.marker_length);
      for (int c = 0; c < 4; ++c) {
        const Eigen::Vector3d p = w * corners[c];
        object.emplace_back(p.x(), p.y(), p.z());
        image.emplace_back(m.corners[c].x(), m.corners[c].y());
      }
    }
    if (seen < board.min_markers)
      throw CalibrationRefused(cam + ": frame " + std::to_string(f) + " shows " +
                               std::to_string(seen) + " of the " +
                               std::to_string(board.marker_count()) + " markers of board '" +
                               board.name + "' (at least " + std::to_string(board.min_markers) +
                               " are needed): is the board on the table and in view?");
    markers += seen;
  }
  const cv::Matx33d camera(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  cv::Mat rvec, tvec;
  // SQPnP finds the global optimum without a starting guess (OpenCV 4.6's IPPE returned wrong
  // rotations for a board off the z = 0 plane); Levenberg-Marquardt then polishes the
  // reprojection error over every corner.
  auto solve = [&] {
    if (!cv::solvePnP(object, image, camera, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_SQPNP))
      throw CalibrationRefused(cam + ": PnP found no pose for the board");
    cv::solvePnPRefineLM(object, image, camera, cv::noArray(), rvec, tvec);
  };
  // Squared reprojection error of each marker (its four corners).
  auto marker_errors = [&] {
    std::vector<cv::Point2d> projected;
    cv::projectPoints(object, rvec, tvec, camera, cv::noArray(), projected);
    std::vector<double> e(image.size() / 4, 0.0);
    for (std::size_t i = 0; i < image.size(); ++i) {
      const cv::Point2d d = projected[i] - image[i];
      e[i / 4] += d.dot(d) / 4.0;
    }
    return e;
  };
  solve();
  // A marker partly hidden (by a fixture standing in front of the board) still decodes but with
  // corners off: markers more than twice the bound off are left out, up to a quarter of them.
  std::vector<double> errors = marker_errors();
  const double outlier = 2.0 * board.max_reprojection_px;
  std::vector<cv::Point3d> kept_object;
  std::vector<cv::Point2d> kept_image;
  for (std::size_t m = 0; m < errors.size(); ++m)
    if (std::sqrt(errors[m]) <= outlier)
      for (std::size_t c = 4 * m; c < 4 * m + 4; ++c) {
        kept_object.push_back(object[c]);
        kept_image.push_back(image[c]);
      }
  const int rejected = markers - static_cast<int>(kept_image.size() / 4);
  if (rejected > markers / 4)
    throw CalibrationRefused(cam + ": " + std::to_string(rejected) + " of " +
                             std::to_string(markers) + " board markers disagree with board '" +
                             board.name + "' by more than " + fixed(outlier, 3) +
                             " px (a moved or bent board, or a wrong board description?)");
  if (rejected > 0) {
    object = std::move(kept_object);
    image = std::move(kept_image);
    solve();
    errors = marker_errors();
  }
  double sum = 0.0;
  for (double e : errors) sum += e;
  const double rms = std::sqrt(sum / static_cast<double>(errors.size()));
  if (!(rms <= board.max_reprojection_px))
    throw CalibrationRefused(cam + ": RMS reprojection error " + fixed(rms, 3) +
                             " px is above the bound of " + fixed(board.max_reprojection_px, 3) +
                             " px (a moved or bent board, or a wrong board description?)");
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) camera_from_world.linear()(i, j) = r.at<double>(i, j);
    camera_from_world.translation()(i) = tvec.at<double>(i);
  }
  CameraCalibration c;
  c.camera = frames.front().camera;
  c.info = frames.front().info;
  c.world_from_camera = camera_from_world.inverse();
  c.reprojection_px = rms;
  c.frames = static_cast<int>(frames.size());
  c.markers = markers - rejected;
  c.rejected_markers = rejected;
  c.board = board.name;
  c.date = utc_now_iso8601();
  return c;
}

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string calibration_yaml(const CameraCalibration& c) {
  const Eigen::Quaterniond q(c.world_from_camera.linear());
  const Eigen::Vector3d t = c.world_from_camera.translation();
  const Eigen::Matrix4d m = c.world_from_camera.matrix();
  std::ostringstream s;
  s << "# Camera calibration (narrate perception calibrate): the camera's optical frame (x right,\n"
       "# y down, z forward) in the world, found from a marker board on the table.\n";
  s << "camera: " << quoted(c.camera) << "\n";
  s << "date: " << quoted(c.date) << "\n";
  s << "board: " << quoted(c.board) << "\n";
  s << "frames: " << c.frames << "\n";
  s << "markers: " << c.markers << "\n";
  s << "rejected_markers: " << c.rejected_markers << "\n";
  s << "reprojection_error_px: " << fixed(c.reprojection_px, 6) << "\n";
  s << "intrinsics:\n";
  s << "  width: " << c.info.width << "\n  height: " << c.info.height << "\n";
  s << "  distortion_model: " << quoted(c.info.distortion_model) << "\n";
  s << "  d: " << list(c.info.d) << "\n";
  s << "  k: " << list(c.info.k) << "\n";
  s << "  r: " << list(c.info.r) << "\n";
  s << "  p: " << list(c.info.p) << "\n";
  s << "extrinsics:  # world_from_camera\n";
  s << "  translation: " << list(std::vector<double>{t.x(), t.y(), t.z()}) << "\n";
  s << "  quaternion: " << list(std::vector<double>{q.x(), q.y(), q.z(), q.w()})
    << "  # x, y, z, w\n";
  s << "  matrix:\n";
  for (int i = 0; i < 4; ++i)
    s << "    - " << list(std::vector<double>{m(i, 0), m(i, 1), m(i, 2), m(i, 3)}) << "\n";
  return s.str();
}

CameraCalibration parse_calibration(const std::string& yaml_text, const std::string& where) {
  const YAML::Node root = yaml::load(yaml_text, where);
  yaml::only_keys(root, where,
                  {"camera", "date", "board", "frames", "markers", "rejected_markers",
                   "reprojection_error_px", "intrinsics", "extrinsics"});
  CameraCalibration c;
  c.camera = yaml::text(root, "camera", where);
  c.date = yaml::text(root, "date", where);
  c.board = yaml::text(root, "board", where);
  c.frames = yaml::integer(root, "frames", where);
  c.markers = yaml::integer(root, "markers", where);
  c.rejected_markers =
      root["rejected_markers"] ? yaml::integer(root, "rejected_markers", where) : 0;
  c.reprojection_px = yaml::number(root, "reprojection_error_px", where);
  const YAML::Node in = yaml::field(root, "intrinsics", where);
  const std::string ip = where + ": intrinsics";
  yaml::only_keys(in, ip, {"width", "height", "distortion_model", "d", "k", "r", "p"});
  c.info.width = yaml::integer(in, "width", ip);
  c.info.height = yaml::integer(in, "height", ip);
  c.info.distortion_model = yaml::text(in, "distortion_model", ip);
  c.info.d = numbers(in, "d", 0, ip);
  const auto k = numbers(in, "k", 9, ip), r = numbers(in, "r", 9, ip), p = numbers(in, "p", 12, ip);
  std::copy(k.begin(), k.end(), c.info.k.begin());
  std::copy(r.begin(), r.end(), c.info.r.begin());
  std::copy(p.begin(), p.end(), c.info.p.begin());
  c.info.intrinsics(ip);
  const YAML::Node ex = yaml::field(root, "extrinsics", where);
  const std::string ep = where + ": extrinsics";
  yaml::only_keys(ex, ep, {"translation", "quaternion", "matrix"});
  const auto t = numbers(ex, "translation", 3, ep), q = numbers(ex, "quaternion", 4, ep);
  const Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
  if (std::abs(quat.norm() - 1.0) > 1e-6)
    throw InputError(yaml::at(ex["quaternion"], ep) + "quaternion: not a unit quaternion");
  c.world_from_camera = Eigen::Isometry3d::Identity();
  c.world_from_camera.linear() = quat.normalized().toRotationMatrix();
  c.world_from_camera.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  if (ex["matrix"]) {
    // The matrix is written for people and other tools; when present it must agree.
    const YAML::Node rows = ex["matrix"];
    if (!rows.IsSequence() || rows.size() != 4)
      throw InputError(yaml::at(rows, ep) + "matrix: expected 4 rows of 4 numbers");
    const Eigen::Matrix4d m = c.world_from_camera.matrix();
    for (std::size_t i = 0; i < 4; ++i) {
      if (!rows[i].IsSequence() || rows[i].size() != 4)
        throw InputError(yaml::at(rows[i], ep) + "matrix: expected 4 rows of 4 numbers");
      for (std::size_t j = 0; j < 4; ++j) {
        double v = 0.0;
        try {
          v = rows[i][j].as<double>();
        } catch (const YAML::Exception&) {
          throw InputError(yaml::at(rows[i], ep) + "matrix: expected numbers");
        }
        if (!(std::abs(v - m(static_cast<int>(i), static_cast<int>(j))) < 1e-6))
          throw InputError(yaml::at(rows[i], ep) +
                           "matrix: disagrees with translation and quaternion");
      }
    }
  }
  return c;
}

CameraCalibration read_calibration(const std::string& path) {
  return parse_calibration(read_text_file(path), path);
}

void write_calibration(const std::string& path, const CameraCalibration& c) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write calibration '" + path + "'");
  out << calibration_yaml(c);
  out.close();
  if (!out) throw InputError("cannot write calibration '" + path + "'");
}

}  // namespace narrate::perception
