// The simulated sensor's noise. Every random number is a hash of (seed, camera, frame, stream,
// pixel): no generator state, so a pixel's noise never depends on the order of evaluation and a
// frame can be reproduced alone.

#include "narrate/sim/camera_noise.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "narrate/core/error.hpp"
#include "narrate/core/fnv1a.hpp"

namespace narrate::sim {
namespace {

std::uint64_t splitmix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Independent streams of one frame's random numbers.
enum Stream : std::uint64_t { kColour = 1, kDepthPixel = 2, kDepthField = 3, kEdge = 4, kHole = 5 };

class FrameRandom {
 public:
  FrameRandom(std::uint64_t seed, const std::string& camera, std::uint64_t frame)
      : key_(splitmix(seed ^ splitmix(frame ^ splitmix(fnv1a64(camera))))) {}
  // SplitMix64's output at position `index` of the stream's own sequence (streams 2^40 apart,
  // far more than a frame's pixels): one mixing per number.
  std::uint64_t bits(std::uint64_t stream, std::uint64_t index) const {
    return splitmix(key_ + ((stream << 40) + index) * 0x9e3779b97f4a7c15ull);
  }
  /// Uniform in [0, 1).
  double uniform(std::uint64_t stream, std::uint64_t index) const {
    return static_cast<double>(bits(stream, index) >> 11) * 0x1.0p-53;
  }
  /// Zero mean, unit variance: the sum of four 16-bit uniforms (Irwin-Hall, within +-3.46).
  double normal(std::uint64_t stream, std::uint64_t index) const {
    const std::uint64_t b = bits(stream, index);
    // The integer sum is what adding the four as doubles gives (exact below 2^53).
    const std::uint64_t s =
        (b & 0xffffu) + ((b >> 16) & 0xffffu) + ((b >> 32) & 0xffffu) + (b >> 48);
    return (static_cast<double>(s) / 65536.0 - 2.0) * std::sqrt(3.0);
  }

 private:
  std::uint64_t key_;
};

// The sum of three 7-bit uniforms in 21 random bits: 0 .. 381.
unsigned sum21(std::uint64_t bits) {
  return static_cast<unsigned>((bits & 0x7fu) + ((bits >> 7) & 0x7fu) + ((bits >> 14) & 0x7fu));
}
constexpr unsigned kSums21 = 382;

// The zero-mean, unit-variance normal that sum21() stands for: three uniforms, each at the middle
// of its step (Irwin-Hall, within +-3; variance 1 - 2^-14, taken as 1).
double normal_of_sum21(unsigned s) { return ((static_cast<double>(s) + 1.5) / 128.0 - 1.5) * 2.0; }

// The unit normals at the nodes of the smooth field's grid (drawn once per frame, not four
// times per pixel), row-major, nodes_x a row.
std::vector<double> field_nodes(const FrameRandom& rnd, int nodes_x, int nodes_y) {
  std::vector<double> nodes(static_cast<std::size_t>(nodes_x) * nodes_y);
  for (std::size_t k = 0; k < nodes.size(); ++k) nodes[k] = rnd.normal(kDepthField, k);
  return nodes;
}

// Where pixels fall between the smooth field's nodes along one image axis: node index, fraction
// of the way to the next, and the axis's factor of the rescaling to unit variance, per pixel
// (computed once per frame, not per pixel).
struct FieldAxis {
  std::vector<int> node;
  std::vector<double> frac;
  std::vector<double> gain;
  FieldAxis(int pixels, int spacing) : node(pixels), frac(pixels), gain(pixels) {
    for (int u = 0; u < pixels; ++u) {
      const double f = static_cast<double>(u) / spacing;
      node[u] = static_cast<int>(f);
      frac[u] = f - node[u];
      gain[u] = 1.0 / std::sqrt((1 - frac[u]) * (1 - frac[u]) + frac[u] * frac[u]);
    }
  }
};

// The smooth part of the depth noise at pixel (u, v): bilinear between unit normals on a grid
// of nodes, rescaled to unit variance everywhere (interpolation alone would lower it mid-cell;
// the bilinear weights' squares sum to a product of one factor per axis).
double field(const std::vector<double>& nodes, const FieldAxis& cols, const FieldAxis& rows, int u,
             int v, int nodes_x) {
  const int iu = cols.node[u], iv = rows.node[v];
  const double a = cols.frac[u], b = rows.frac[v];
  const double* top = &nodes[static_cast<std::size_t>(iv) * nodes_x + iu];
  const double* bottom = top + nodes_x;
  const double n =
      (1 - b) * ((1 - a) * top[0] + a * top[1]) + b * ((1 - a) * bottom[0] + a * bottom[1]);
  return n * cols.gain[u] * rows.gain[v];
}

// True when a neighbour of (u, v) has no return or jumps in depth: a stereo matcher finds no
// match there (occlusion shadow, mixed pixels), so RealSense leaves a hole.
bool at_edge(const DepthImage& d, int u, int v, const DepthNoise& m) {
  const float z = d.at(u, v);
  const double jump = std::max(m.edge_jump_m, m.edge_jump_relative * z);
  auto differs = [&](float q) { return q <= 0.0f || std::abs(q - z) > jump; };
  if (u > 0 && v > 0 && u + 1 < d.width && v + 1 < d.height) {
    // Inside the image: the eight neighbours without bounds tests.
    const float* above = &d.metres[static_cast<std::size_t>(v - 1) * d.width + u];
    const float* here = above + d.width;
    const float* below = here + d.width;
    return differs(above[-1]) || differs(above[0]) || differs(above[1]) || differs(here[-1]) ||
           differs(here[1]) || differs(below[-1]) || differs(below[0]) || differs(below[1]);
  }
  for (int dv = -1; dv <= 1; ++dv)
    for (int du = -1; du <= 1; ++du) {
      const int x = u + du, y = v + dv;
      if ((du == 0 && dv == 0) || x < 0 || y < 0 || x >= d.width || y >= d.height) continue;
      if (differs(d.at(x, y))) return true;
    }
  return false;
}

// std::lround, to the same integer, without a library call for the values >= 0 that a frame
// rounds a million times.
long round_half_up(double x) {
  if (x < 0.0) return std::lround(x);
  long r = static_cast<long>(x + 0.5);
  if (static_cast<double>(r) - x > 0.5) --r;  // x + 0.5 rounded up to the next integer
  return r;
}

void check_frame(const RgbdFrame& f) {
  const int w = f.camera.intrinsics.width, h = f.camera.intrinsics.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  if (f.color.width != w || f.color.height != h || f.color.pixels.size() != 3 * n)
    throw InputError("camera '" + f.camera.name + "': colour image does not match the camera's " +
                     std::to_string(w) + "x" + std::to_string(h));
  if (f.depth.width != w || f.depth.height != h || f.depth.metres.size() != n)
    throw InputError("camera '" + f.camera.name + "': depth image does not match the camera's " +
                     std::to_string(w) + "x" + std::to_string(h));
}

}  // namespace

SensorModel realsense_d435i() {
  SensorModel m;
  m.model = "RealSense D435i (colour 640x480, depth aligned to colour)";
  return m;
}

SensorModel realsense_d455() {
  SensorModel m;
  m.model = "RealSense D455 (colour 640x480, depth aligned to colour)";
  return m;
}

SensorModel sensor_model_for(const std::string& camera_name) {
  return camera_name == "side" ? realsense_d455() : realsense_d435i();
}

SensorImages apply_sensor_noise(const RgbdFrame& ideal, const SensorModel& model,
                                std::uint64_t seed, std::uint64_t frame_index) {
  check_frame(ideal);
  const int w = ideal.camera.intrinsics.width, h = ideal.camera.intrinsics.height;
  const FrameRandom rnd(seed, ideal.camera.name, frame_index);
  SensorImages out;
  out.camera = ideal.camera;
  out.width = w;
  out.height = h;
  out.color = ideal.color;
  // One random number per pixel: 21 bits for each of its three channels. A digital number plus
  // noise rounds as the noise does (the number is whole), so the rounded noise of each of the 382
  // sums is looked up.
  std::array<int, kSums21> offset{};
  for (unsigned k = 0; k < kSums21; ++k)
    offset[k] = static_cast<int>(std::lround(model.color.sigma * normal_of_sum21(k)));
  std::uint8_t* rgb = out.color.pixels.data();
  for (std::size_t p = 0; p < out.color.pixels.size() / 3; ++p) {
    const std::uint64_t b = rnd.bits(kColour, p);
    for (int k = 0; k < 3; ++k) {
      std::uint8_t& v = rgb[3 * p + k];
      v = static_cast<std::uint8_t>(std::clamp(v + offset[sum21(b >> (21 * k))], 0, 255));
    }
  }

  const DepthNoise& m = model.depth;
  const int spacing = std::max(1, m.correlation_px);
  const int nodes_x = w / spacing + 2;
  const std::vector<double> nodes = field_nodes(rnd, nodes_x, h / spacing + 2);
  const FieldAxis cols(w, spacing), rows(h, spacing);
  out.depth_mm.assign(static_cast<std::size_t>(w) * h, 0);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      const double z = ideal.depth.at(u, v);
      if (!(z >= m.min_range_m && z <= m.max_range_m)) continue;
      if (rnd.uniform(kHole, i) < m.random_dropout) continue;
      if (at_edge(ideal.depth, u, v, m) && rnd.uniform(kEdge, i) < m.edge_dropout) continue;
      const double sigma = m.sigma_base_m + m.sigma_quadratic * z * z;
      const double n = std::sqrt(0.5) * rnd.normal(kDepthPixel, i) +
                       std::sqrt(0.5) * field(nodes, cols, rows, u, v, nodes_x);
      const double noisy = z + sigma * n;
      if (!(noisy >= m.min_range_m && noisy <= m.max_range_m)) continue;
      const long q = round_half_up(noisy * 1000.0);  // whole millimetres
      out.depth_mm[i] = static_cast<std::uint16_t>(std::clamp(q, 0L, 65535L));
    }
  return out;
}

RgbdFrame render_ideal(const Renderer& renderer, const std::vector<VisualShape>& shapes,
                       const Camera& camera, const SensorModel& model) {
  RgbdFrame f = renderer.render(shapes, camera);
  if (model.color.supersample > 1)
    f.color = renderer.render_color(shapes, camera, model.color.supersample);
  return f;
}

SensorImages render_sensor(const Renderer& renderer, const std::vector<VisualShape>& shapes,
                           const Camera& camera, const SensorModel& model, std::uint64_t seed,
                           std::uint64_t frame_index) {
  return apply_sensor_noise(render_ideal(renderer, shapes, camera, model), model, seed,
                            frame_index);
}

std::vector<SensorImages> render_sensors(const Renderer& renderer,
                                         const std::vector<VisualShape>& shapes,
                                         const std::vector<Camera>& cameras, std::uint64_t seed,
                                         std::uint64_t frame_index) {
  std::vector<SensorModel> models;
  std::vector<int> supersample;
  for (const auto& c : cameras) {
    models.push_back(sensor_model_for(c.name));
    supersample.push_back(models.back().color.supersample);
  }
  // Each camera's noise on its own thread as soon as its frame is drawn.
  std::vector<SensorImages> out(cameras.size());
  renderer.render_views(shapes, cameras, supersample, [&](std::size_t i, const RgbdFrame& ideal) {
    out[i] = apply_sensor_noise(ideal, models[i], seed, frame_index);
  });
  return out;
}

}  // namespace narrate::sim
