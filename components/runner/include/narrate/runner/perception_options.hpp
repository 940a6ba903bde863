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
  double stale_after_s = 0.5;  ///< an object not observed for this long is stale
};

/// What perception did over an episode.
struct PerceptionFigures {
  long frames = 0;                                       ///< camera frames read (every camera)
  long rejected_frames = 0;                              ///< frames refused by validation
  double latency_ms_median = 0.0, latency_ms_p99 = 0.0;  ///< wall, per camera frame
  /// Position error of the objects observed in a frame and not in a hand, against the truth at
  /// that instant, over the episode, mm (no sample: 0).
  double error_mm_median = 0.0, error_mm_max = 0.0;
  long error_samples = 0;
  std::string worst_object;  ///< the object of error_mm_max
  /// Their yaw error, modulo each shape's symmetry (cubes 90 deg), over the same samples, deg.
  double yaw_error_deg_median = 0.0, yaw_error_deg_max = 0.0;
  std::string worst_yaw_object;          ///< the object of yaw_error_deg_max
  long stale_waits = 0;                  ///< times the arms held for a stale estimate
  bool planned_on_estimate = true;       ///< false: measured only, the plan was made on the truth
  std::vector<std::string> calibration;  ///< per camera: "front: 1.2 mm, 0.08 deg off the truth"
};

}  // namespace narrate::runner
