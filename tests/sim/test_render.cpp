// The software renderer: geometry against the pinhole model, metric depth, determinism, and
// ArUco markers that OpenCV's detector finds with the right ids.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>

#include "narrate/core/error.hpp"
#include "narrate/sim/render.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::sim {
namespace {

VisualShape shape(const Shape& s, const Vec3& p, const Rgba& c, int marker = -1) {
  return {s, Pose{p, Quat::Identity()}, Appearance{c, marker}};
}

cv::Mat to_mat(const RgbImage& img) {
  cv::Mat m(img.height, img.width, CV_8UC3);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.at(x, y);
      m.at<cv::Vec3b>(y, x) = cv::Vec3b(p[2], p[1], p[0]);
    }
  return m;
}

TEST(Render, ASphereLandsWhereThePinholeModelSaysWithMetricDepth) {
  // Camera 1 m above the origin looking down; a 2 cm sphere at (0.1, 0.05, 0.3).
  const Camera cam = look_at("down", Vec3(0, 0, 1.0), Vec3::Zero(), 640, 480, 45.0, Vec3::UnitX());
  const Vec3 c(0.1, 0.05, 0.3);
  RenderOptions o;
  o.shadows = false;
  const RgbdFrame f = Renderer(o).render({shape(Shape::sphere(0.02), c, {1, 0, 0, 1})}, cam);
  ASSERT_EQ(f.color.width, 640);
  ASSERT_EQ(f.depth.height, 480);
  double su = 0, sv = 0, n = 0, zmin = 1e9;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u)
      if (f.depth.at(u, v) > 0) {
        su += u;
        sv += v;
        n += 1;
        zmin = std::min<double>(zmin, f.depth.at(u, v));
      }
  ASSERT_GT(n, 50);
  const Vec3 pc = cam.world_from_camera.inverse() * c;
  const Intrinsics& k = cam.intrinsics;
  EXPECT_NEAR(su / n, k.fx * pc.x() / pc.z() + k.cx, 0.5);
  EXPECT_NEAR(sv / n, k.fy * pc.y() / pc.z() + k.cy, 0.5);
  EXPECT_NEAR(zmin, 1.0 - 0.3 - 0.02, 1e-3);  // nearest point of the sphere, along the axis
  // The disc's area matches the projected radius (within a pixel of rim).
  const double r_px = k.fx * 0.02 / pc.z();
  EXPECT_NEAR(n, M_PI * r_px * r_px, 2 * M_PI * r_px);
  // Background has no depth; the sphere is red.
  EXPECT_EQ(f.depth.at(0, 0), 0.0f);
  const std::uint8_t* centre = f.color.at(static_cast<int>(su / n), static_cast<int>(sv / n));
  EXPECT_GT(centre[0], 150);
  EXPECT_LT(centre[1], 40);
}

TEST(Render, BoxDepthIsThePlaneDistance) {
  const Camera cam = look_at("down", Vec3(0, 0, 0.8), Vec3::Zero(), 320, 240, 40.0, Vec3::UnitX());
  const RgbdFrame f = Renderer().render(
      {shape(Shape::box(Vec3(0.4, 0.4, 0.1)), Vec3(0, 0, 0.05), {0.5, 0.5, 0.5, 1})}, cam);
  for (int v = 100; v < 140; v += 7)
    for (int u = 140; u < 180; u += 7) EXPECT_NEAR(f.depth.at(u, v), 0.7, 1e-4);
}

TEST(Render, IsDeterministicAndShowsTheScene) {
  World w = build_world(make_scene(Task::Stack, 2));
  const SceneSpec scene = make_scene(Task::Stack, 2);
  const Renderer r;
  const auto shapes = w.visuals();
  const RgbdFrame a = r.render(shapes, scene.camera("viewer"));
  const RgbdFrame b = r.render(shapes, scene.camera("viewer"));
  EXPECT_EQ(a.color.pixels, b.color.pixels);
  EXPECT_EQ(a.depth.metres, b.depth.metres);
  // The top camera sees the blue cube's top where the cube is, at the right depth.
  const Camera& top = scene.camera("top");
  const RgbdFrame t = r.render(shapes, top);
  const Vec3 blue = w.object_pose("blue_cube").position + Vec3(0, 0, 0.02);
  const Vec3 pc = top.world_from_camera.inverse() * blue;
  const int u =
      static_cast<int>(std::lround(top.intrinsics.fx * pc.x() / pc.z() + top.intrinsics.cx));
  const int v =
      static_cast<int>(std::lround(top.intrinsics.fy * pc.y() / pc.z() + top.intrinsics.cy));
  EXPECT_NEAR(t.depth.at(u, v), pc.z(), 2e-3);
  // Some pixels of the top face are the cube's blue (the band around the marker).
  int bluish = 0;
  for (int dv = -12; dv <= 12; ++dv)
    for (int du = -12; du <= 12; ++du) {
      const std::uint8_t* p = t.color.at(u + du, v + dv);
      bluish += p[2] > p[0] + 60 && p[2] > p[1] + 40;
    }
  EXPECT_GT(bluish, 5);
}

TEST(Render, ASurfaceDrawnBehindANearerOneShowsOnlyWhereTheNearerDoesNot) {
  // A large plate behind a smaller box: drawn after the box (rows and pixels the box already
  // covers are passed over) or before it, the images are the same, and the plate shows around
  // the box at its own depth.
  const Camera cam = look_at("down", Vec3(0, 0, 1.0), Vec3::Zero(), 320, 240, 50.0, Vec3::UnitX());
  const VisualShape near = shape(Shape::box(Vec3(0.2, 0.2, 0.1)), Vec3(0, 0, 0.3), {1, 0, 0, 1});
  const VisualShape far = shape(Shape::box(Vec3(1.5, 1.5, 0.02)), Vec3(0, 0, 0), {0, 0, 1, 1});
  const Renderer r;
  const RgbdFrame after = r.render({near, far}, cam);
  const RgbdFrame before = r.render({far, near}, cam);
  EXPECT_EQ(after.depth.metres, before.depth.metres);
  EXPECT_EQ(after.color.pixels, before.color.pixels);
  EXPECT_NEAR(after.depth.at(160, 120), 1.0 - 0.35, 1e-4);  // the box's top
  EXPECT_NEAR(after.depth.at(10, 10), 1.0 - 0.01, 1e-4);    // the plate around it
}

TEST(Render, ColourIsSupersampledWhereTheImageHasEdgesAndNowhereElse) {
  // A red box on a blue plate seen from above: away from the box's outline the 2x image is the
  // 1x one to the byte (a flat neighbourhood averages to its centre); along the outline it has
  // colours between the two that point sampling cannot give.
  const Camera cam = look_at("down", Vec3(0, 0, 1.0), Vec3::Zero(), 320, 240, 50.0, Vec3::UnitX());
  const std::vector<VisualShape> shapes{
      shape(Shape::box(Vec3(0.2, 0.2, 0.1)), Vec3(0.013, 0.007, 0.05), {1, 0, 0, 1}),
      shape(Shape::box(Vec3(1.5, 1.5, 0.02)), Vec3(0, 0, -0.01), {0, 0, 1, 1})};
  RenderOptions o;
  o.shadows = false;  // two flat colours: every pixel is the box's or the plate's
  const Renderer r(o);
  const RgbImage point = r.render_color(shapes, cam, 1);
  const RgbImage smooth = r.render_color(shapes, cam, 2);
  ASSERT_EQ(point.pixels.size(), smooth.pixels.size());
  const auto differs = [&](const RgbImage& img, int x, int y) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        for (int k = 0; k < 3; ++k)
          if (img.at(x + dx, y + dy)[k] != img.at(x, y)[k]) return true;
    return false;
  };
  int flat = 0, edge = 0, between = 0;
  for (int y = 1; y + 1 < point.height; ++y)
    for (int x = 1; x + 1 < point.width; ++x) {
      const std::uint8_t* p = point.at(x, y);
      const std::uint8_t* q = smooth.at(x, y);
      if (!differs(point, x, y)) {
        ++flat;
        ASSERT_TRUE(std::equal(p, p + 3, q)) << x << "," << y;
        continue;
      }
      ++edge;
      // Mixed red and blue: both channels partly lit.
      between += q[0] > 10 && q[2] > 10;
    }
  EXPECT_GT(flat, 10 * edge);  // the premise: mostly flat, an outline
  EXPECT_GT(edge, 100);
  EXPECT_GT(between, edge / 4) << "the outline is anti-aliased";
}

TEST(Render, EachCamerasFrameIsHandedOnAsSoonAsItIsDrawn) {
  const SceneSpec scene = make_scene(Task::Stack, 3);
  const auto shapes = build_world(scene).visuals();
  const std::vector<Camera> cameras{scene.camera("front"), scene.camera("side")};
  const Renderer r;
  std::vector<RgbdFrame> handed(cameras.size());
  std::vector<int> calls(cameras.size(), 0);
  const auto frames =
      r.render_views(shapes, cameras, {2, 1}, [&](std::size_t i, const RgbdFrame& f) {
        handed[i] = f;  // each camera's own slot, from its own thread
        ++calls[i];
      });
  ASSERT_EQ(frames.size(), cameras.size());
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    EXPECT_EQ(calls[i], 1) << cameras[i].name;
    EXPECT_EQ(handed[i].color.pixels, frames[i].color.pixels) << cameras[i].name;
    EXPECT_EQ(handed[i].depth.metres, frames[i].depth.metres) << cameras[i].name;
  }
}

TEST(Render, CubeMarkersAreRealArucoMarkers) {
  const SceneSpec scene = make_scene(Task::Stack, 2);
  World w = build_world(scene);
  const Renderer r;
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  for (const char* cube : {"blue_cube", "red_cube", "green_cube", "orange_cube"}) {
    const Pose p = w.object_pose(cube);
    const int id = w.object_spec(cube).parts[0].appearance.marker_id;
    // Close and oblique: the top and one side face are both in view.
    const Camera cam =
        look_at("close", p.position + Vec3(0.12, -0.05, 0.22), p.position, 640, 480, 45.0);
    const RgbdFrame f = r.render(w.visuals(), cam);
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(to_mat(f.color), dict, corners, ids);
    // Neighbouring cubes may be in view too; this cube's id must be found.
    ASSERT_NE(std::count(ids.begin(), ids.end(), id), 0) << cube;
    // The top face's marker centre projects from the cube's top centre.
    const Vec3 pc = cam.world_from_camera.inverse() * (p.position + Vec3(0, 0, 0.02));
    const cv::Point2f expected(
        static_cast<float>(cam.intrinsics.fx * pc.x() / pc.z() + cam.intrinsics.cx),
        static_cast<float>(cam.intrinsics.fy * pc.y() / pc.z() + cam.intrinsics.cy));
    double best = 1e9;
    for (std::size_t i = 0; i < corners.size(); ++i) {
      if (ids[i] != id) continue;
      const auto& c = corners[i];
      const cv::Point2f m = (c[0] + c[1] + c[2] + c[3]) * 0.25f;
      best = std::min(best, static_cast<double>(cv::norm(m - expected)));
    }
    EXPECT_LT(best, 3.0) << cube;
  }
}

TEST(Render, MarkerBitsComeFromTheDictionary) {
  const auto bits = aruco_marker_bits(1);
  ASSERT_EQ(bits.size(), 36u);
  for (int i = 0; i < 6; ++i) {  // the border is black
    EXPECT_EQ(bits[i], 0);
    EXPECT_EQ(bits[30 + i], 0);
    EXPECT_EQ(bits[6 * i], 0);
    EXPECT_EQ(bits[6 * i + 5], 0);
  }
  EXPECT_NE(aruco_marker_bits(1), aruco_marker_bits(2));
  EXPECT_THROW(aruco_marker_bits(50), InputError);
}

TEST(Render, PngsAreWrittenAndBadOnesRefused) {
  const auto dir = std::filesystem::temp_directory_path() / "narrate_sim_png_test";
  std::filesystem::create_directories(dir);
  const SceneSpec scene = make_scene(Task::Clean, 0);
  World w = build_world(scene);
  const Renderer r;
  const RgbImage img = r.render_color(w.visuals(), scene.camera("viewer").resized(320, 240), 2);
  const std::string path = (dir / "clean.png").string();
  write_png(path, img);
  const cv::Mat back = cv::imread(path);
  ASSERT_EQ(back.cols, 320);
  ASSERT_EQ(back.rows, 240);
  const std::uint8_t* p = img.at(100, 100);
  EXPECT_EQ(back.at<cv::Vec3b>(100, 100), cv::Vec3b(p[2], p[1], p[0]));
  write_depth_png((dir / "depth.png").string(), r.render(w.visuals(), scene.camera("top")).depth);
  EXPECT_EQ(cv::imread((dir / "depth.png").string(), cv::IMREAD_UNCHANGED).type(), CV_16UC1);
  EXPECT_THROW(write_png("/nonexistent/dir/x.png", img), InputError);
  EXPECT_THROW(write_png(path, RgbImage{}), InputError);
  Camera bad = scene.camera("viewer");
  bad.intrinsics.width = 0;
  EXPECT_THROW(r.render(w.visuals(), bad), InputError);
  std::filesystem::remove_all(dir);
}

TEST(Render, PngBytesAreTheFilesBytes) {
  const SceneSpec scene = make_scene(Task::Stack, 0);
  World w = build_world(scene);
  const RgbImage img = Renderer().render_color(w.visuals(), scene.camera("front"), 1);
  const std::vector<std::uint8_t> png = encode_png(img);
  const cv::Mat back = cv::imdecode(png, cv::IMREAD_COLOR);
  ASSERT_EQ(back.cols, 640);
  ASSERT_EQ(back.rows, 480);
  EXPECT_EQ(cv::norm(back, to_mat(img), cv::NORM_INF), 0.0);  // lossless
  EXPECT_THROW(encode_png(RgbImage{}), InputError);
  RgbImage short_rows = img;
  short_rows.pixels.pop_back();
  EXPECT_THROW(encode_png(short_rows), InputError);
}

}  // namespace
}  // namespace narrate::sim
