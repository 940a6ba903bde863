#pragma once
// How perception runs in the loop (--perception, --scene estimated) and what it measured. Plain
// values: this header is included wherever run options are.

#include <string>
#include <vector>

namespace narrate::runner {

/// Perception in the loop: the cameras, their rate, the calibrations, when an estimate is stale.
struct PerceptionOptions {
  bool enabled = false;          ///< render the cameras and estimate the scene
  bool plan_on_estimate = true;  ///< the language and MPC blocks plan on the estimate (else truth)
  double frame_period_s = 0.1;   ///< sim time between camera frames (10 Hz); a multiple of the
                                 ///< MPC period
  std::vector<std::string> cameras{"front", "side"};
  /// Calibration files (narrate perception calibrate); empty: every camera is calibrated from
  /// the board on the table before the episode, as `perception calibrate` does.
  std::vector<std::string> calibration_files;
  /// What perception looks for (narrate perception cell's JSON); empty: the scene's (one
  /// process) or the simulator's /perception/cell (the perception participant).
  std::string cell_file;
  double stale_after_s = 0.5;  ///< an object not observed for this long is stale
};

/// Physics ticks of `tick_period` s between camera frames; throws InputError for a period that
/// is not > 0 or no cameras. Frames are taken at the ticks that are multiples of it.
int frame_ticks_of(const PerceptionOptions& o, double tick_period);

/// Where perception believes a camera is: its calibration's optical frame in the world, and the
/// calibration's RMS reprojection error.
struct CalibratedCamera {
  std::string camera;
  double position[3] = {0.0, 0.0, 0.0};          ///< m
  double orientation[4] = {0.0, 0.0, 0.0, 1.0};  ///< quaternion x, y, z, w
  double reprojection_px = 0.0;
};

/// What perception did over an episode.
struct PerceptionFigures {
  long frames = 0;           ///< camera frames read (every camera)
  long rejected_frames = 0;  ///< frames refused by validation
  /// Frames a later one overtook before they were read (the perception participant behind a
  /// robot on its own clock); left out.
  long overtaken_frames = 0;
  double latency_ms_median = 0.0, latency_ms_p99 = 0.0;  ///< wall, per camera frame
  /// Position error of the objects observed in a frame and not in a hand, against the truth at
  /// that instant, over the episode, mm (no sample: 0).
  double error_mm_median = 0.0, error_mm_max = 0.0;
  long error_samples = 0;
  std::string worst_object;  ///< the object of error_mm_max
  /// Their yaw error, modulo each shape's symmetry (cubes 90 deg), over the same samples, deg.
  double yaw_error_deg_median = 0.0, yaw_error_deg_max = 0.0;
  std::string worst_yaw_object;           ///< the object of yaw_error_deg_max
  long stale_waits = 0;                   ///< times the arms held for a stale estimate
  bool planned_on_estimate = true;        ///< false: measured only, the plan was made on the truth
  std::vector<CalibratedCamera> cameras;  ///< the calibrations it used, in the options' order
  /// Per camera, in a simulated cell only: "front: 1.2 mm, 0.08 deg off the true pose" (the
  /// judge's, from `cameras` and the truth).
  std::vector<std::string> calibration;
};

}  // namespace narrate::runner
