#pragma once
// A deterministic software renderer: robots and objects (colours, ArUco markers) seen through a
// pinhole camera, as an RGB image and a metric depth image. No GPU and no display needed.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "narrate/sim/camera.hpp"
#include "narrate/sim/geometry.hpp"

namespace narrate::sim {

/// 8-bit RGB, row-major, 3 bytes per pixel.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
  const std::uint8_t* at(int u, int v) const {
    return &pixels[3 * (static_cast<std::size_t>(v) * width + u)];
  }
};

/// Depth along the camera's optical axis (z), metres per pixel; 0 where nothing was hit.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> metres;
  float at(int u, int v) const { return metres[static_cast<std::size_t>(v) * width + u]; }
};

/// One RGB-D frame with the camera (intrinsics and pose) that took it.
struct RgbdFrame {
  Camera camera;
  RgbImage color;
  DepthImage depth;
};

/// Look of the rendering.
struct RenderOptions {
  Vec3 light_direction{0.35, -0.45, 1.0};  ///< towards the key light, world frame
  double ambient = 0.38;
  double diffuse = 0.55;
  double headlight = 0.12;   ///< light from the camera, so faces turned away stay readable
  bool shadows = true;       ///< shadows of the key light (a shadow map over the table)
  double near_plane = 0.02;  ///< m
};

/// Renders lists of posed shapes. Single-threaded and free of global state: the same input gives
/// the same pixels. Keeps its buffers between frames, so use one Renderer per thread.
class Renderer {
 public:
  explicit Renderer(RenderOptions options = {});
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  /// RGB and depth at the camera's resolution.
  RgbdFrame render(const std::vector<VisualShape>& shapes, const Camera& camera) const;
  /// Every camera's frame of one instant: depth as render() gives it and colour as
  /// render_color() with that camera's `supersample` gives it, bit for bit, with the shapes
  /// tessellated and the shadow map drawn once for all of them and the cameras drawn at once
  /// (one thread each). `each`, when given, is called on a camera's thread with its index and
  /// frame as soon as that frame is drawn (a sensor model's noise: the cameras need not wait for
  /// each other). Throws InputError for a bad camera or a wrong number of factors.
  std::vector<RgbdFrame> render_views(
      const std::vector<VisualShape>& shapes, const std::vector<Camera>& cameras,
      const std::vector<int>& supersample,
      const std::function<void(std::size_t, const RgbdFrame&)>& each = {}) const;
  /// Every camera's depth of the shapes alone (no colour, no shadows), one thread per camera.
  std::vector<DepthImage> render_depths(const std::vector<VisualShape>& shapes,
                                        const std::vector<Camera>& cameras) const;
  /// RGB only, anti-aliased: a pixel that differs from one of its eight neighbours (an edge: a
  /// silhouette, a marker's cell, a shadow's border) is the average of `supersample` x
  /// `supersample` samples; elsewhere its neighbourhood is flat and its centre is that average.
  RgbImage render_color(const std::vector<VisualShape>& shapes, const Camera& camera,
                        int supersample = 2) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Side of the marker drawn on a box face (its black border included) over the face's side: a
/// marker on a 4 cm cube face is 0.66 * 4 cm = 2.64 cm. Perception needs it as the printed size.
double marker_side_fraction();

/// The bits of ArUco marker `id` of OpenCV's DICT_4X4_50 with its one-cell black border: 6 x 6,
/// row-major, 1 = white. Throws InputError for an id outside 0-49.
std::vector<std::uint8_t> aruco_marker_bits(int id);

/// An 8-bit RGB image as the bytes of a PNG file (to send it without a file); throws InputError
/// when the image is empty or malformed.
std::vector<std::uint8_t> encode_png(const RgbImage& image);
/// Writes an 8-bit RGB PNG; throws InputError naming the path on failure.
void write_png(const std::string& path, const RgbImage& image);
/// Writes depth as a 16-bit PNG in millimetres (the RealSense convention); 0 = no depth.
void write_depth_png(const std::string& path, const DepthImage& depth);

}  // namespace narrate::sim
