#pragma once
// Perception in the loop as one block, built from data alone: the cell as perception knows it
// (perception::PerceptionCell), each camera's calibration and the robot's own description. It
// takes the cameras' frames at their rate, estimates the scene, and tracks held objects and the
// estimates' age. The perception participant runs it with no simulator; the one-process run
// builds the same setup from its scene (scene_perception.hpp) and calls it at the same ticks, so
// both plan on the same estimate.

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/episode/cell.hpp"
#include "narrate/episode/stages.hpp"
#include "narrate/perception/calibration.hpp"
#include "narrate/perception/camera_frame.hpp"
#include "narrate/perception/cell_json.hpp"
#include "narrate/runner/perception_options.hpp"

namespace narrate::perception {
struct FrameObservations;
}  // namespace narrate::perception

namespace narrate::runner {

/// What the perception block is built from.
struct PerceptionSetup {
  perception::PerceptionCell cell;  ///< markers, object models, fixtures, described objects
  /// One per camera of the options, in their order.
  std::vector<perception::CameraCalibration> calibrations;
  episode::CellDescription robot;  ///< the arms' URDFs and bases (the robot self-filter's)
};

/// A calibration file (narrate perception calibrate's YAML) as read: its text travels as is, so
/// whoever parses it gets the same calibration to the bit.
struct CalibrationFile {
  std::string path, text;
  perception::CameraCalibration calibration;  ///< the text parsed
};

/// Calibration files by the camera each is of, every file read once (the first file of a
/// camera wins). Throws InputError for a file that cannot be read or parsed.
std::map<std::string, CalibrationFile> calibration_files(const std::vector<std::string>& paths);

/// The judge's score of what the planner was told against the truth: the position and yaw
/// error of every object observed at sim time t (stamped t, by a camera) and not in a hand,
/// frames of objects left out. The one-process run and the simulator participant (from
/// /scene/estimated) score alike, so both verdicts give the same figures.
class PerceptionScore {
 public:
  /// The movable objects of `objects` are scored, with their yaw symmetries (a cube's yaw is
  /// compared modulo 90 deg).
  explicit PerceptionScore(const std::vector<perception::DescribedObject>& objects);
  /// The planner's objects at t (as perception told them) against the truth at t.
  void add(double t, const std::vector<ObjectState>& planned,
           const std::vector<ObjectState>& truth);
  /// Sets the error fields of `f` (medians, maxima, samples, worst objects).
  void fill(PerceptionFigures& f) const;

 private:
  std::map<std::string, int> symmetry_;
  std::vector<double> error_mm_, yaw_error_deg_;
  double max_mm_ = 0.0, max_deg_ = 0.0;
  std::string worst_, worst_yaw_;
};

/// The perception block of an episode (see the file comment).
class ScenePerception {
 public:
  /// `arms`: the arms as the loop drives them (episode::arm_setups of setup.robot). Throws
  /// InputError for a bad option, a calibration of the wrong camera or an arm whose URDF the
  /// self-filter cannot read.
  ScenePerception(const PerceptionSetup& setup, const std::vector<episode::ArmSetup>& arms,
                  const PerceptionOptions& options, double tick_period);
  ~ScenePerception();
  ScenePerception(ScenePerception&&) noexcept;
  ScenePerception& operator=(ScenePerception&&) noexcept;

  /// True when sim time t is a frame tick (a multiple of the frame period) not yet taken.
  bool frame_due(double t) const;
  /// The cameras' frames of sim time t (one per camera; a missing one is a camera that did not
  /// deliver), with the arms measured then (the order of the arms): observed, fused, and the
  /// tracker updated. A frame that fails validation is counted and left out. `truth`, when
  /// given, scores the estimate (figures only; never planned on).
  void take_frames(double t, const std::vector<episode::ArmInput>& arms,
                   const std::vector<perception::CameraFrame>& frames,
                   const std::vector<ObjectState>* truth = nullptr);
  /// The objects the planner is told at sim time t for the arms measured as `arms`.
  std::vector<ObjectState> objects(double t, const std::vector<episode::ArmInput>& arms);
  /// The newest observations, one per camera (markers, clusters), for inspection topics.
  const std::vector<perception::FrameObservations>& observations() const;
  /// The figures so far (the calibration lines are the judge's: left empty).
  PerceptionFigures figures() const;
  /// The cameras it reads, in the order it fuses them.
  const std::vector<std::string>& cameras() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace narrate::runner
