// The simulated RGB-D sensor's noise model: seeded and reproducible, depth noise growing with
// distance, whole millimetres, holes at depth edges, colour noise.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "narrate/core/error.hpp"
#include "narrate/sim/camera_noise.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/scenes.hpp"
#include "narrate/sim/world.hpp"

namespace narrate::sim {
namespace {

// A camera looking straight down at a grey plate `height` below it, a small box in the middle
// (for depth edges).
RgbdFrame plate(double height, bool with_box) {
  const Camera cam =
      look_at("front", Vec3(0, 0, height), Vec3::Zero(), 320, 240, 40.0, Vec3::UnitX());
  std::vector<VisualShape> shapes{{Shape::box(Vec3(3, 3, 0.01)),
                                   Pose{Vec3(0, 0, -0.005), Quat::Identity()},
                                   Appearance{{0.5, 0.5, 0.5, 1}, -1}}};
  if (with_box)
    shapes.push_back({Shape::box(Vec3(0.1, 0.1, 0.1)), Pose{Vec3(0, 0, 0.05), Quat::Identity()},
                      Appearance{{0.8, 0.2, 0.2, 1}, -1}});
  RenderOptions o;
  o.shadows = false;
  return Renderer(o).render(shapes, cam);
}

struct Stats {
  double mean = 0.0, rms = 0.0;
  int holes = 0, n = 0;
};

// Depth error (mm) of the noisy image against the ideal one over the pixels the mask keeps.
template <typename Keep>
Stats depth_error(const RgbdFrame& ideal, const SensorImages& noisy, Keep keep) {
  Stats s;
  double sum = 0.0, sq = 0.0;
  for (int v = 0; v < noisy.height; ++v)
    for (int u = 0; u < noisy.width; ++u) {
      if (!keep(u, v)) continue;
      ++s.n;
      const std::uint16_t mm = noisy.depth_at(u, v);
      if (mm == 0) {
        ++s.holes;
        continue;
      }
      const double e = mm - 1000.0 * ideal.depth.at(u, v);
      sum += e;
      sq += e * e;
    }
  const int valid = s.n - s.holes;
  s.mean = sum / valid;
  s.rms = std::sqrt(sq / valid);
  return s;
}

TEST(SensorNoise, TheSameSeedAndFrameGiveTheSameImagesAndOthersDiffer) {
  const RgbdFrame f = plate(0.8, true);
  const SensorModel m = realsense_d435i();
  const SensorImages a = apply_sensor_noise(f, m, 7, 3), b = apply_sensor_noise(f, m, 7, 3);
  EXPECT_EQ(a.depth_mm, b.depth_mm);
  EXPECT_EQ(a.color.pixels, b.color.pixels);
  EXPECT_NE(apply_sensor_noise(f, m, 7, 4).depth_mm, a.depth_mm);
  EXPECT_NE(apply_sensor_noise(f, m, 8, 3).depth_mm, a.depth_mm);
  EXPECT_NE(apply_sensor_noise(f, m, 7, 3).color.pixels, f.color.pixels);
}

TEST(SensorNoise, DepthNoiseGrowsWithTheSquareOfTheDistance) {
  const SensorModel m = realsense_d435i();
  const auto all = [](int, int) { return true; };
  double previous = 0.0;
  for (double z : {0.5, 0.75, 1.0}) {
    const RgbdFrame f = plate(z, false);
    const Stats s = depth_error(f, apply_sensor_noise(f, m, 1, 0), all);
    const double sigma = 1000.0 * (m.depth.sigma_base_m + m.depth.sigma_quadratic * z * z);
    // About 1 mm at 0.5 m, 2.4 mm at 1 m; whole millimetres add 1/12 mm^2 of variance.
    EXPECT_NEAR(s.rms, std::sqrt(sigma * sigma + 1.0 / 12), 0.2 * sigma) << z;
    EXPECT_NEAR(s.mean, 0.0, 0.2) << z;
    EXPECT_GT(s.rms, previous);
    previous = s.rms;
    EXPECT_LT(s.holes, s.n / 100) << z;  // only the rare random holes on a flat plate
  }
}

TEST(SensorNoise, DepthEdgesLoseTheirDepth) {
  const RgbdFrame f = plate(0.8, true);
  const SensorImages n = apply_sensor_noise(f, realsense_d435i(), 1, 0);
  auto edge = [&](int u, int v) {
    const float z = f.depth.at(u, v);
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        const int x = std::clamp(u + du, 0, f.depth.width - 1),
                  y = std::clamp(v + dv, 0, f.depth.height - 1);
        if (std::abs(f.depth.at(x, y) - z) > 0.02) return true;
      }
    return false;
  };
  const Stats at_edges = depth_error(f, n, edge);
  const Stats elsewhere = depth_error(f, n, [&](int u, int v) { return !edge(u, v); });
  ASSERT_GT(at_edges.n, 200);  // the premise: the box's outline is in view
  EXPECT_NEAR(static_cast<double>(at_edges.holes) / at_edges.n, 0.8, 0.08);
  EXPECT_LT(static_cast<double>(elsewhere.holes) / elsewhere.n, 0.003);
}

TEST(SensorNoise, ColourNoiseHasTheModelsSpread) {
  RgbdFrame f = plate(0.8, false);
  const SensorImages n = apply_sensor_noise(f, realsense_d455(), 1, 0);
  double sq = 0.0;
  for (std::size_t i = 0; i < f.color.pixels.size(); ++i) {
    const double e = static_cast<double>(n.color.pixels[i]) - f.color.pixels[i];
    sq += e * e;
  }
  EXPECT_NEAR(std::sqrt(sq / f.color.pixels.size()), 2.0, 0.25);
}

TEST(SensorNoise, AFrameThatDoesNotMatchItsCameraIsRejected) {
  RgbdFrame f = plate(0.8, false);
  f.depth.metres.resize(10);
  EXPECT_THROW(apply_sensor_noise(f, realsense_d435i(), 1, 0), InputError);
}

TEST(SensorNoise, EachSceneCameraHasItsModel) {
  EXPECT_THAT(sensor_model_for("front").model, ::testing::HasSubstr("D435i"));
  EXPECT_THAT(sensor_model_for("side").model, ::testing::HasSubstr("D455"));
}

TEST(SensorNoise, CamerasRenderedTogetherGiveEachCamerasOwnImagesBitForBit) {
  // render_sensors shares the tessellation and the shadow map and draws the cameras at once;
  // what each camera sees must not change for it.
  const SceneSpec scene = make_scene(Task::Stack, 4);
  const auto shapes = build_world(scene).visuals();
  const Renderer renderer;
  const std::vector<Camera> cameras{scene.camera("front"), scene.camera("side")};
  const auto together = render_sensors(renderer, shapes, cameras, 7, 3);
  ASSERT_EQ(together.size(), 2u);
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const SensorImages alone =
        render_sensor(renderer, shapes, cameras[i], sensor_model_for(cameras[i].name), 7, 3);
    EXPECT_EQ(together[i].color.pixels, alone.color.pixels) << cameras[i].name;
    EXPECT_EQ(together[i].depth_mm, alone.depth_mm) << cameras[i].name;
  }
  EXPECT_THROW(renderer.render_views(shapes, cameras, {2}), InputError);
}

}  // namespace
}  // namespace narrate::sim
