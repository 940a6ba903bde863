#pragma once
// Perception in the loop as one block: the simulated cameras' frames at their rate, the scene
// estimator, and the scene tracker that carries held objects and ages the estimates. The
// one-process run calls it at MPC ticks; the camera and perception participants run the same
// parts on the same ticks, so both compositions plan on the same estimate.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/episode/stages.hpp"
#include "narrate/language/llm.hpp"
#include "narrate/perception/camera_frame.hpp"
#include "narrate/runner/perception_options.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::perception {
struct CellDescription;
struct FrameObservations;
}  // namespace narrate::perception

namespace narrate::runner {

/// Physics ticks of `tick_period` s between camera frames; throws InputError for a period that
/// is not > 0 or no cameras. Frames are taken at the ticks that are multiples of it.
int frame_ticks_of(const PerceptionOptions& o, double tick_period);

/// A camera's colour image (rgb8 or bgr8, rows padded or not) as the renderer's packed RGB, to
/// encode or write as a PNG. Throws InputError naming `what` for another encoding or too few
/// bytes.
sim::RgbImage rgb_image_of(const perception::ColorImage& image, const std::string& what);

/// A camera's colour image as the Task Planner is shown it with --vision: a PNG (see
/// rgb_image_of).
language::ChatImage chat_image_of(const perception::ColorImage& image);

/// The simulated cameras of a scene: each one's noisy frame of the scene posed from the
/// simulator's published state (sim::posed_visuals), seeded by (seed, camera, frame index).
/// The sim source of a camera participant, and the cameras of the one-process run.
class SimCameras {
 public:
  SimCameras(const sim::SceneSpec& scene, std::vector<std::string> cameras, unsigned seed,
             double frame_period_s);
  ~SimCameras();
  SimCameras(SimCameras&&) noexcept;
  SimCameras& operator=(SimCameras&&) noexcept;
  /// The frames at sim time t with the arms (episode_arms order) and objects as published.
  std::vector<perception::CameraFrame> capture(double t, const std::vector<episode::ArmInput>& arms,
                                               const std::vector<ObjectState>& objects) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The judge's score of what the planner was told against the truth: the position and yaw
/// error of every object observed at sim time t (stamped t, by a camera) and not in a hand,
/// frames of objects left out. The one-process run and the simulator participant (from
/// /scene/estimated) score alike, so both verdicts give the same figures.
class PerceptionScore {
 public:
  /// `scene`'s objects with their yaw symmetries from `cell` (a cube's yaw is compared modulo
  /// 90 deg).
  PerceptionScore(const sim::SceneSpec& scene, const perception::CellDescription& cell);
  /// The same, with the cell `scene` describes (perception::cell_from_scene).
  explicit PerceptionScore(const sim::SceneSpec& scene);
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
  /// Calibrates the cameras (or reads `options.calibration_files`). Throws InputError for a bad
  /// option or file, perception::CalibrationRefused for a calibration above its bound.
  ScenePerception(const sim::SceneSpec& scene, const std::vector<episode::ArmSetup>& arms,
                  const PerceptionOptions& options, unsigned seed, double tick_period);
  ~ScenePerception();
  ScenePerception(ScenePerception&&) noexcept;
  ScenePerception& operator=(ScenePerception&&) noexcept;

  /// True when sim time t is a frame tick (a multiple of the frame period) not yet taken.
  bool frame_due(double t) const;
  /// The cameras' frames of sim time t (one per camera; a missing one is a camera that did not
  /// deliver), with the arms measured then (the order of episode_arms): observed, fused, and
  /// the tracker updated. A frame that fails validation is counted and left out. `truth`, when
  /// given, scores the estimate (figures only; never planned on).
  void take_frames(double t, const std::vector<episode::ArmInput>& arms,
                   const std::vector<perception::CameraFrame>& frames,
                   const std::vector<ObjectState>* truth = nullptr);
  /// The objects the planner is told at sim time t for the arms measured as `arms`.
  std::vector<ObjectState> objects(double t, const std::vector<episode::ArmInput>& arms);
  /// The newest observations, one per camera (markers, clusters), for inspection topics.
  const std::vector<perception::FrameObservations>& observations() const;
  /// The figures so far.
  PerceptionFigures figures() const;
  /// The cameras it reads, in the order it fuses them.
  const std::vector<std::string>& cameras() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace narrate::runner
