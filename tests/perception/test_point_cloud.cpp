// Pinhole projection round trips, look-at frames, and depth images to points with bad inputs.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "narrate/core/error.hpp"
#include "narrate/perception/point_cloud.hpp"

namespace narrate::perception {
namespace {

PinholeCamera overhead() {
  return PinholeCamera::look_at("overhead", PinholeIntrinsics::from_fov(64, 48, 1.0),
                                {0.5, 0.0, 1.0}, {0.5, 0.0, 0.0}, {1.0, 0.0, 0.0});
}

TEST(PinholeCamera, ProjectUnprojectRoundTrip) {
  const PinholeCamera cam =
      PinholeCamera::look_at("front", PinholeIntrinsics{}, {1.2, 0.0, 0.6}, {0.4, 0.0, 0.0});
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.4, 0.1, 0.02), Eigen::Vector3d(0.6, -0.2, 0.1)}) {
    const auto px = cam.project(p);
    ASSERT_TRUE(px.has_value());
    const double depth = (cam.world_from_camera.inverse() * p).z();
    EXPECT_LT((cam.unproject(px->x(), px->y(), depth) - p).norm(), 1e-12);
  }
  EXPECT_FALSE(cam.project({2.0, 0.0, 1.0}).has_value());  // behind the camera
}

TEST(PinholeCamera, LookAtCentresTheTargetAndKeepsUpUp) {
  const PinholeCamera cam = overhead();
  const auto centre = cam.project({0.5, 0.0, 0.0});
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), cam.intrinsics.cx, 1e-9);
  EXPECT_NEAR(centre->y(), cam.intrinsics.cy, 1e-9);
  // "up" (+x in the world) is towards the top of the image (smaller rows).
  EXPECT_LT(cam.project({0.6, 0.0, 0.0})->y(), centre->y());
}

TEST(PinholeCamera, RejectsBadIntrinsics) {
  PinholeIntrinsics k;
  k.fx = -1.0;
  EXPECT_THROW(k.validate(), InputError);
  k = PinholeIntrinsics{};
  k.width = 0;
  try {
    k.validate("wrist");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("wrist: image size"));
  }
}

TEST(DepthToPoints, FlatTableAtOneMetre) {
  const PinholeCamera cam = overhead();
  DepthImage img{64, 48, std::vector<float>(64 * 48, 1.0f)};
  img.depth[5] = 0.0f;           // no return
  img.depth[6] = std::nanf("");  // no return
  img.depth[7] = 9.0f;           // beyond range
  const auto pts = depth_to_points(img, cam);
  EXPECT_EQ(pts.size(), 64u * 48u - 3u);
  for (const auto& p : pts) EXPECT_NEAR(p.z(), 0.0, 1e-9);
  img.depth[4] = 0.0f;  // on the stride-4 grid (u = 4 of row 0)
  EXPECT_EQ(depth_to_points(img, cam, {}, 4).size(), 16u * 12u - 1u);
}

TEST(DepthToPoints, ReportsEachPointsPixel) {
  const PinholeCamera cam = overhead();
  DepthImage img{64, 48, std::vector<float>(64 * 48, 1.0f)};
  img.depth[5] = 0.0f;
  std::vector<std::size_t> pixels;
  const auto pts = depth_to_points(img, cam, {}, 1, &pixels);
  ASSERT_EQ(pixels.size(), pts.size());
  EXPECT_EQ(pixels[4], 4u);
  EXPECT_EQ(pixels[5], 6u);  // pixel 5 has no return
  const std::size_t i = 1000;
  EXPECT_LT((pts[i] - cam.unproject(static_cast<double>(pixels[i] % 64),
                                    static_cast<double>(pixels[i] / 64), 1.0))
                .norm(),
            1e-12);
}

TEST(DepthToPoints, MismatchedImageIsRejected) {
  const PinholeCamera cam = overhead();
  DepthImage img{32, 24, std::vector<float>(32 * 24, 1.0f)};
  EXPECT_THROW(depth_to_points(img, cam), InputError);
  DepthImage short_img{64, 48, std::vector<float>(10, 1.0f)};
  EXPECT_THROW(depth_to_points(short_img, cam), InputError);
}

}  // namespace
}  // namespace narrate::perception
