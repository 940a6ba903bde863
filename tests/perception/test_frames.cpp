// Camera frames and camera info from outside: every bad field is rejected with its name, and the
// estimator counts a rejected frame instead of reading it.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "common/error_of.hpp"
#include "narrate/core/error.hpp"
#include "narrate/perception/camera_frame.hpp"
#include "narrate/perception/scene_estimator.hpp"
#include "sim_views.hpp"

namespace narrate::perception {
namespace {

using ::testing::HasSubstr;

CameraFrame good_frame() {
  CameraFrame f;
  f.camera = "front";
  f.info = CameraInfo::from(PinholeIntrinsics{});
  f.color.width = 640;
  f.color.height = 480;
  f.color.data.assign(640 * 480 * 3, 128);
  f.depth.width = 640;
  f.depth.height = 480;
  f.depth.data.assign(640 * 480, 800);
  return f;
}

template <typename F>
std::string error_of(F&& f) {
  return narrate::testing::input_error_of(std::forward<F>(f));
}

TEST(CameraFrame, AGoodFrameGivesItsIntrinsics) {
  const PinholeIntrinsics k = validate_frame(good_frame());
  EXPECT_EQ(k.width, 640);
  EXPECT_DOUBLE_EQ(k.fx, PinholeIntrinsics{}.fx);
}

TEST(CameraFrame, AWrongSizeIsRejectedNamingTheField) {
  CameraFrame f = good_frame();
  f.color.width = 320;
  EXPECT_THAT(error_of([&] { validate_frame(f); }),
              HasSubstr("camera 'front': color.width x height: 320x480"));
  f = good_frame();
  f.depth.height = 240;
  EXPECT_THAT(error_of([&] { validate_frame(f); }), HasSubstr("depth.width x height"));
  f = good_frame();
  f.depth.data.resize(100);
  EXPECT_THAT(error_of([&] { validate_frame(f); }), HasSubstr("depth.data: 100 values"));
  f = good_frame();
  f.color.data.resize(7);
  EXPECT_THAT(error_of([&] { validate_frame(f); }), HasSubstr("color.data: 7 bytes"));
}

TEST(CameraFrame, ANanOrZeroIntrinsicIsRejectedNamingTheField) {
  CameraFrame f = good_frame();
  f.info.k[0] = std::nan("");
  EXPECT_THAT(
      error_of([&] { validate_frame(f); }),
      HasSubstr("camera 'front': camera_info.k[0] (fx): must be finite and > 0, found nan"));
  f = good_frame();
  f.info.k[4] = 0.0;
  EXPECT_THAT(error_of([&] { validate_frame(f); }), HasSubstr("k[4] (fy): must be finite and > 0"));
  f = good_frame();
  f.info.k[5] = std::nan("");
  EXPECT_THAT(error_of([&] { validate_frame(f); }), HasSubstr("k[5] (cy): must be finite"));
  f = good_frame();
  f.info.width = 0;
  EXPECT_THAT(error_of([&] { validate_frame(f); }), HasSubstr("camera_info.width"));
}

TEST(CameraFrame, AWrongEncodingIsRejected) {
  CameraFrame f = good_frame();
  f.depth.encoding = "32FC1";
  EXPECT_THAT(error_of([&] { validate_frame(f); }), HasSubstr("depth.encoding: \"32FC1\""));
  f = good_frame();
  f.color.encoding = "mono8";
  EXPECT_THAT(error_of([&] { validate_frame(f); }), HasSubstr("color.encoding"));
}

TEST(CameraInfoJson, ReadsTheRosFieldsAndRejectsBadOnes) {
  const CameraInfo good = parse_camera_info_json(camera_info_json(CameraInfo::from({})), "ci");
  EXPECT_DOUBLE_EQ(good.k[0], PinholeIntrinsics{}.fx);
  EXPECT_THAT(error_of([] {
                parse_camera_info_json(
                    R"({"width": 640, "height": 480, "k": [null, 0, 320, 0, 600, 240, 0, 0, 1]})",
                    "CI.json");
              }),
              HasSubstr("CI.json.k[0] (fx): must be finite and > 0, found nan"));
  EXPECT_THAT(error_of([] {
                parse_camera_info_json(R"({"width": 640, "height": 480, "K": []})", "CI.json");
              }),
              HasSubstr("unknown key \"K\""));
  EXPECT_THAT(error_of([] { parse_camera_info_json("[1, 2]", "CI.json"); }),
              HasSubstr("expected a JSON object"));
}

TEST(SceneEstimator, ABadFrameIsRejectedAndCountedNotRead) {
  const auto v = testing::view_of(sim::make_scene(sim::Task::Stack, 1));
  SceneEstimator e = testing::estimator_for(v);
  CameraFrame bad = v.frames.front();
  bad.info.k[0] = 0.0;
  EXPECT_THAT(error_of([&] { e.observe(bad); }), HasSubstr("k[0] (fx)"));
  CameraFrame unknown = v.frames.front();
  unknown.camera = "wrist";
  EXPECT_THAT(error_of([&] { e.observe(unknown); }),
              HasSubstr("camera 'wrist': not calibrated (calibrated cameras: front, side)"));
  // Valid camera info that differs from the calibration's (the camera changed its mode).
  CameraFrame other = v.frames.front();
  other.info.k[0] += 10.0;
  other.info.p[0] += 10.0;
  EXPECT_THAT(error_of([&] { e.observe(other); }),
              HasSubstr("camera_info.k[0] (fx) is 635.221 but the calibration has 625.221"));
  EXPECT_EQ(e.stats().frames, 3);
  EXPECT_EQ(e.stats().rejected_frames, 3);
  // The estimator still reads good frames afterwards.
  EXPECT_NO_THROW(e.observe(v.frames.front()));
  EXPECT_EQ(e.stats().rejected_frames, 3);
}

TEST(ColorImage, ItsLayoutIsReadAndABadOneRefusedByName) {
  ColorImage img = good_frame().color;
  img.step = 640 * 3 + 8;  // padded rows
  img.data.assign(static_cast<std::size_t>(img.step) * 479 + 640 * 3, 7);
  const ColorLayout l = color_layout(img, "front colour");
  EXPECT_EQ(l.row, 640u * 3);
  EXPECT_EQ(l.step, 640u * 3 + 8);
  EXPECT_FALSE(l.bgr);
  EXPECT_GT(encode_png(img, "front colour").size(), 8u);
  img.data.pop_back();
  EXPECT_THAT(error_of([&] { color_layout(img, "front colour"); }),
              HasSubstr("front colour holds fewer bytes than its size says"));
  img.encoding = "mono8";
  EXPECT_THAT(error_of([&] { encode_png(img, "front colour"); }),
              HasSubstr("front colour is mono8, not rgb8 or bgr8"));
  img.encoding = "bgr8";
  img.width = 0;
  EXPECT_THAT(error_of([&] { color_layout(img, "front colour"); }),
              HasSubstr("front colour is 0 x 480 pixels"));
}

}  // namespace
}  // namespace narrate::perception
