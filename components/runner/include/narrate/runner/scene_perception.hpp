#pragma once
// Perception in a simulated cell: the simulated cameras' frames, the perception block's setup as
// the scene gives it (the cell, the calibrations, the robot), and the judge's view of how far
// the calibrations are from the truth. The one-process run uses it beside the block; the camera
// and simulator participants publish what it gives.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/episode/stages.hpp"
#include "narrate/language/llm.hpp"
#include "narrate/perception/camera_frame.hpp"
#include "narrate/runner/perception_block.hpp"
#include "narrate/runner/perception_options.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::perception {
struct CellDescription;
struct FrameObservations;
}  // namespace narrate::perception

namespace narrate::runner {

/// A camera's colour image (rgb8 or bgr8, rows padded or not) as the renderer's packed RGB, to
/// encode or write as a PNG. Throws InputError naming `what` for another encoding or too few
/// bytes.
sim::RgbImage rgb_image_of(const perception::ColorImage& image, const std::string& what);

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

/// Perception's description of a simulated cell (perception::cell_from_scene and
/// described_objects), read back from its JSON as /perception/cell carries it.
perception::PerceptionCell perception_cell_of(const sim::SceneSpec& scene);

/// A simulated camera's calibration on the scene's board (10 noisy frames, seeded) as the YAML
/// the camera latches on /camera/NAME/calibration. Throws perception::CalibrationRefused.
std::string sim_camera_calibration_yaml(const sim::SceneSpec& scene, const std::string& camera,
                                        unsigned seed);
/// That YAML read back: what the perception participant gets from it, to the bit.
perception::CameraCalibration sim_camera_calibration(const sim::SceneSpec& scene,
                                                     const std::string& camera, unsigned seed);

/// The perception block's setup for a simulated cell, as the perception participant receives it:
/// the scene's perception cell, each camera's calibration (from `o.calibration_files`, else
/// sim_camera_calibration) and the robot as the simulator describes it. Throws InputError for a
/// camera without a file when files are given.
PerceptionSetup perception_setup_of(const sim::SceneSpec& scene, const PerceptionOptions& o,
                                    unsigned seed);

/// The judge's lines on the cameras perception calibrated: "front: 1.20 mm, 0.080 deg off the
/// true pose", for each camera of the scene among `cameras`.
std::vector<std::string> calibration_lines(const sim::SceneSpec& scene,
                                           const std::vector<CalibratedCamera>& cameras);

}  // namespace narrate::runner
