#pragma once
// Camera extrinsics from an ArUco board lying on the table at a documented pose: the pose of the
// camera in the world is found from the board's markers, never copied from a simulator. The
// default board is perception/config/calibration_board.yaml, compiled into the binary.

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "narrate/perception/camera_frame.hpp"

namespace narrate::perception {

/// A grid of ArUco markers (DICT_4X4_50) on a flat board, and where it lies in the world.
/// Marker `first_id + row * cols + col` has its centre at board x = (col - (cols - 1) / 2) *
/// pitch, y = ((rows - 1) / 2 - row) * pitch, z = thickness; its up direction is the board's +y.
struct CalibrationBoard {
  std::string name = "board";
  int rows = 0;
  int cols = 0;
  int first_id = 0;
  double marker_length = 0.0;  ///< printed black square's side, m
  double pitch = 0.0;          ///< centre-to-centre distance, m
  double thickness = 0.0;      ///< marker plane above the surface the board lies on, m
  Eigen::Isometry3d world_from_board = Eigen::Isometry3d::Identity();  ///< on the table top
  double max_reprojection_px = 1.0;  ///< a calibration above this RMS error is refused
  int min_markers = 8;               ///< fewer markers seen in a frame: the view is refused

  int marker_count() const { return rows * cols; }
  bool contains(int id) const { return id >= first_id && id < first_id + marker_count(); }
  /// The pose of marker `id`'s frame (see MarkerPose) in the world.
  Eigen::Isometry3d world_from_marker(int id) const;
};

/// Parses a board from YAML (`name, rows, cols, first_id, marker_length, pitch, thickness,
/// pose: {x, y, z, yaw_deg}, max_reprojection_px, min_markers`); throws InputError naming the key.
CalibrationBoard parse_calibration_board(const std::string& yaml_text, const std::string& where);
/// The board compiled into the binary (perception/config/calibration_board.yaml).
const CalibrationBoard& default_calibration_board();

/// A camera's calibration: what the perception participant reads to place a camera.
struct CameraCalibration {
  std::string camera;
  CameraInfo info;  ///< the intrinsics used (from the camera's own camera info)
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();  ///< optical frame
  double reprojection_px = 0.0;  ///< RMS over every board corner used
  int frames = 0;
  int markers = 0;           ///< marker observations used, all frames together
  int rejected_markers = 0;  ///< observations left out as outliers (partly hidden markers)
  std::string board;
  std::string date;  ///< ISO 8601 UTC, when it was computed
};

/// A calibration the views do not support (too few markers, reprojection above the bound).
class CalibrationRefused : public std::runtime_error {
 public:
  explicit CalibrationRefused(const std::string& message) : std::runtime_error(message) {}
};

/// Calibrates one camera from frames of the board (the same camera, unmoved; more frames average
/// the noise). Every frame must show at least `board.min_markers` board markers; the pose is
/// the PnP solution over every corner of every frame, refined by Levenberg-Marquardt; marker
/// observations more than twice the bound off are left out (at most a quarter). Throws
/// CalibrationRefused when a frame shows too few markers, too many disagree, or the RMS
/// reprojection error exceeds `board.max_reprojection_px`; InputError for a bad frame.
CameraCalibration calibrate_camera(const std::vector<CameraFrame>& frames,
                                   const CalibrationBoard& board);

/// A calibration as YAML (camera, intrinsics, extrinsics as translation + quaternion and 4x4
/// matrix, reprojection error, frames, markers, board, date).
std::string calibration_yaml(const CameraCalibration& calibration);
/// Parses calibration_yaml's text; throws InputError naming `where` and the key.
CameraCalibration parse_calibration(const std::string& yaml_text, const std::string& where);
/// Reads a calibration file written by calibration_yaml; throws InputError naming the path and key.
CameraCalibration read_calibration(const std::string& path);
/// Writes calibration_yaml to `path`; throws InputError when it cannot.
void write_calibration(const std::string& path, const CameraCalibration& calibration);

/// The current UTC time as ISO 8601 (`2026-12-16T10:04:05Z`).
std::string utc_now_iso8601();

}  // namespace narrate::perception
