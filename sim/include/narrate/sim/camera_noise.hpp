#pragma once
// The simulated RGB-D sensor: the renderer's ideal images turned into what a RealSense driver
// publishes (rgb8 colour, 16UC1 depth in millimetres) through a documented, seeded noise model.
// The noise is part of the contract: perception is measured against these images.

#include <cstdint>
#include <string>
#include <vector>

#include "narrate/sim/render.hpp"

namespace narrate::sim {

/// Depth errors of an active-stereo camera. The RMS error of stereo depth grows with the square
/// of the distance (sigma_z = z^2 * subpixel / (focal * baseline)), so sigma(z) = base +
/// quadratic * z^2, half of its variance independent per pixel and half a smooth field (bilinear
/// between nodes every `correlation_px` pixels), as the matching window correlates neighbours.
struct DepthNoise {
  double sigma_base_m = 0.0004;       ///< m, at z = 0
  double sigma_quadratic = 0.002;     ///< m per m^2: 0.9 mm at 0.5 m, 2.4 mm at 1 m
  int correlation_px = 8;             ///< spacing of the smooth field's nodes, pixels
  double edge_jump_m = 0.008;         ///< a neighbour this much nearer/farther is an edge, m ...
  double edge_jump_relative = 0.015;  ///< ... or this fraction of the depth, whichever is larger
  double edge_dropout = 0.8;          ///< probability that a pixel next to an edge has no depth
  double random_dropout = 0.001;      ///< probability of a hole anywhere
  double min_range_m = 0.1;           ///< nearer returns are missing, m
  double max_range_m = 6.0;           ///< farther returns are missing, m
  // Quantization: depth is published in whole millimetres (16UC1), as RealSense drivers do.
};

/// Colour formation and errors. A real sensor integrates the light over each pixel (and its
/// optics blur), so the colour is averaged over `supersample` x `supersample` samples of each
/// pixel (Renderer::render_color): point-sampled edges would bias sub-pixel marker corners
/// systematically (a board calibration from 1x renders was off by 0.3 deg, from 2x by 0.1 deg).
/// Then independent noise per channel and pixel.
struct ColorNoise {
  int supersample = 2;  ///< 1..4
  double sigma = 2.0;   ///< standard deviation, 8-bit digital numbers
};

/// A camera's sensor model.
struct SensorModel {
  std::string model;  ///< e.g. "RealSense D435i (colour 640x480)"
  DepthNoise depth;
  ColorNoise color;
};

/// RealSense D435i at 640x480 (the `front` camera).
SensorModel realsense_d435i();
/// RealSense D455 at 640x480 (the `side` camera). Same depth noise as the D435i (its wider
/// baseline would halve it; the conservative figure is kept).
SensorModel realsense_d455();
/// The model of a scene camera by name: `side` is the D455, every other camera the D435i.
SensorModel sensor_model_for(const std::string& camera_name);

/// One noisy frame as the camera publishes it: rgb8 colour, depth in mm (0 = no return), and
/// the camera (intrinsics and true pose) that took it.
struct SensorImages {
  Camera camera;
  RgbImage color;
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> depth_mm;  ///< row-major, millimetres
  std::uint16_t depth_at(int u, int v) const {
    return depth_mm[static_cast<std::size_t>(v) * width + u];
  }
};

/// The renderer's frame with the model's noise. The noise of a pixel depends only on (seed,
/// camera name, frame index, pixel), so the same inputs give the same images on every machine.
/// Throws InputError when the colour and depth images do not match the camera.
SensorImages apply_sensor_noise(const RgbdFrame& ideal, const SensorModel& model,
                                std::uint64_t seed, std::uint64_t frame_index);

/// The ideal frame a camera of the model sees: depth from Renderer::render, colour from
/// Renderer::render_color at the model's supersampling.
RgbdFrame render_ideal(const Renderer& renderer, const std::vector<VisualShape>& shapes,
                       const Camera& camera, const SensorModel& model);

/// render_ideal, then apply_sensor_noise: one frame as the simulated camera publishes it.
SensorImages render_sensor(const Renderer& renderer, const std::vector<VisualShape>& shapes,
                           const Camera& camera, const SensorModel& model, std::uint64_t seed,
                           std::uint64_t frame_index);

/// Every camera's noisy frame of one instant, each through its own sensor model (by camera
/// name): the same images render_sensor gives, rendered together (Renderer::render_views), each
/// camera's noise applied on its thread as soon as its frame is drawn.
std::vector<SensorImages> render_sensors(const Renderer& renderer,
                                         const std::vector<VisualShape>& shapes,
                                         const std::vector<Camera>& cameras, std::uint64_t seed,
                                         std::uint64_t frame_index);

}  // namespace narrate::sim
