// Camera frames over the wire (components/nodes/src/sensor_convert.cpp): a frame survives its
// sensor_msgs, and a sample that does not hold what it says is refused naming topic and field.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "narrate/core/error.hpp"
#include "narrate/perception/scene_estimator.hpp"
#include "sensor_convert.hpp"

namespace narrate::nodes {
namespace {

using ::testing::HasSubstr;

perception::CameraFrame small_frame() {
  perception::CameraFrame f;
  f.camera = "front";
  f.stamp = 1.25;
  f.info = perception::CameraInfo::from(PinholeIntrinsics{4, 3, 5.0, 5.0, 1.5, 1.0});
  f.color.width = 4;
  f.color.height = 3;
  f.color.step = 12;
  for (int i = 0; i < 36; ++i) f.color.data.push_back(static_cast<std::uint8_t>(10 + i));
  f.depth.width = 4;
  f.depth.height = 3;
  for (int i = 0; i < 12; ++i) f.depth.data.push_back(static_cast<std::uint16_t>(500 + 300 * i));
  return f;
}

struct Wire {
  sensor_msgs::msg::Image color, depth;
  sensor_msgs::msg::CameraInfo info;
};
Wire to_wire(const perception::CameraFrame& f) {
  const auto h = header_of(f.stamp, camera_topics(f.camera).frame);
  return {to_msg(f.color, h), to_msg(f.depth, h), to_msg(f.info, h)};
}

// The InputError message `convert` throws ("" when it throws none).
template <class F>
std::string refusal(F&& convert) {
  try {
    convert();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SensorConvert, TopicsAreTheRealSenseWrappersNames) {
  const CameraTopics t = camera_topics("side");
  EXPECT_EQ(t.color, "/camera/side/color/image_raw");
  EXPECT_EQ(t.depth, "/camera/side/aligned_depth_to_color/image_raw");
  EXPECT_EQ(t.info, "/camera/side/color/camera_info");
  EXPECT_EQ(t.frame, "side_color_optical_frame");
}

TEST(SensorConvert, StampsAreSimTimeInSecondsAndNanoseconds) {
  const auto t = to_time(12.345);
  EXPECT_EQ(t.sec(), 12);
  EXPECT_EQ(t.nanosec(), 345000000u);
  EXPECT_EQ(to_time(0.9999999999).sec(), 1);  // rounding carries into the seconds
  EXPECT_EQ(to_time(0.9999999999).nanosec(), 0u);
  EXPECT_NEAR(from_time(t), 12.345, 1e-12);
}

TEST(SensorConvert, AFrameSurvivesItsMessages) {
  const perception::CameraFrame f = small_frame();
  const Wire w = to_wire(f);
  EXPECT_EQ(w.color.encoding(), "rgb8");
  EXPECT_EQ(w.depth.encoding(), "16UC1");
  EXPECT_EQ(w.depth.step(), 8u);
  EXPECT_EQ(w.depth.is_bigendian(), 0);
  EXPECT_EQ(w.depth.data()[0], 500 & 0xff);  // little endian
  EXPECT_EQ(w.depth.data()[1], 500 >> 8);
  EXPECT_EQ(w.info.header().frame_id(), "front_color_optical_frame");
  const perception::CameraFrame back = frame_from_msgs("front", 1.25, w.color, &w.depth, w.info);
  EXPECT_EQ(back.color.data, f.color.data);
  EXPECT_EQ(back.depth.data, f.depth.data);
  EXPECT_EQ(back.info.k, f.info.k);
  EXPECT_EQ(back.info.p, f.info.p);
  EXPECT_EQ(back.stamp, 1.25);
  EXPECT_NO_THROW(perception::validate_frame(back));
  const auto colour_only = frame_from_msgs("front", 1.25, w.color, nullptr, w.info);
  EXPECT_FALSE(colour_only.has_depth());
}

TEST(SensorConvert, RowPaddingIsDropped) {
  Wire w = to_wire(small_frame());
  sensor_msgs::msg::Image padded = w.depth;
  padded.step(10);
  padded.data().clear();
  for (int v = 0; v < 3; ++v) {
    padded.data().insert(padded.data().end(), w.depth.data().begin() + 8 * v,
                         w.depth.data().begin() + 8 * (v + 1));
    padded.data().insert(padded.data().end(), {0xee, 0xee});
  }
  EXPECT_EQ(depth_from_msg(padded, "d").data, small_frame().depth.data);
}

TEST(SensorConvert, BadImagesAreRefusedNamingTopicAndField) {
  const Wire w = to_wire(small_frame());
  const std::string ct = camera_topics("front").color, dt = camera_topics("front").depth;
  auto color = [&](auto&& change) {
    sensor_msgs::msg::Image m = w.color;
    change(m);
    return refusal([&] { color_from_msg(m, ct); });
  };
  auto depth = [&](auto&& change) {
    sensor_msgs::msg::Image m = w.depth;
    change(m);
    return refusal([&] { depth_from_msg(m, dt); });
  };
  EXPECT_THAT(color([](auto& m) { m.encoding("mono8"); }), HasSubstr(ct + ": encoding: \"mono8\""));
  EXPECT_THAT(color([](auto& m) { m.step(11); }), HasSubstr(ct + ": step: 11 is less than"));
  EXPECT_THAT(color([](auto& m) { m.data().pop_back(); }),
              HasSubstr(ct + ": data: 35 bytes, but step * height = 36"));
  EXPECT_THAT(color([](auto& m) { m.width(0); }), HasSubstr(ct + ": width x height: 0x3"));
  EXPECT_THAT(color([](auto& m) { m.height(100000); }), HasSubstr(ct + ": width x height"));
  EXPECT_THAT(depth([](auto& m) { m.encoding("32FC1"); }), HasSubstr(dt + ": encoding: \"32FC1\""));
  EXPECT_THAT(depth([](auto& m) { m.is_bigendian(1); }), HasSubstr(dt + ": is_bigendian: 1"));
  EXPECT_THAT(depth([](auto& m) { m.step(6); }), HasSubstr(dt + ": step: 6 is less than"));
  EXPECT_THAT(depth([](auto& m) { m.data().resize(100); }), HasSubstr(dt + ": data: 100 bytes"));
}

TEST(SensorConvert, BadCameraInfoIsRefusedNamingTopicAndField) {
  const Wire w = to_wire(small_frame());
  const std::string it = camera_topics("front").info;
  auto info = [&](auto&& change) {
    sensor_msgs::msg::CameraInfo m = w.info;
    change(m);
    return refusal([&] { info_from_msg(m, it); });
  };
  EXPECT_THAT(info([](auto& m) { m.k()[0] = std::numeric_limits<double>::quiet_NaN(); }),
              HasSubstr(it + ".k[0] (fx): must be finite and > 0, found nan"));
  EXPECT_THAT(info([](auto& m) { m.k()[4] = 0.0; }), HasSubstr(it + ".k[4] (fy)"));
  EXPECT_THAT(info([](auto& m) { m.binning_x(2); }), HasSubstr(it + ": binning_x, binning_y"));
  EXPECT_THAT(info([](auto& m) { m.roi().x_offset(1); }), HasSubstr(it + ": roi"));
  EXPECT_THAT(info([](auto& m) { m.width(0); }), HasSubstr(it + ": width x height"));
}

TEST(SensorConvert, ClustersBecomeAPointCloud2OfXyzAndPackedRgb) {
  perception::FrameObservations o;
  o.camera = "front";
  perception::ClusterObservation a, b;
  a.points = {{0.1, 0.2, 0.3}, {0.4, 0.5, 0.6}};
  b.points = {{-1.0, 0.0, 0.05}};
  o.clusters = {a, b};
  const auto pc = points_to_msg({o}, header_of(2.0, "world"));
  ASSERT_EQ(pc.fields().size(), 4u);
  EXPECT_EQ(pc.fields()[3].name(), "rgb");
  EXPECT_EQ(pc.fields()[3].offset(), 12u);
  EXPECT_EQ(pc.fields()[0].datatype(), sensor_msgs::msg::PointField_Constants::FLOAT32);
  EXPECT_EQ(pc.width(), 3u);
  EXPECT_EQ(pc.height(), 1u);
  EXPECT_EQ(pc.point_step(), 16u);
  EXPECT_EQ(pc.row_step(), 48u);
  ASSERT_EQ(pc.data().size(), 48u);
  float xyz[3];
  std::memcpy(xyz, pc.data().data() + 16, 12);
  EXPECT_FLOAT_EQ(xyz[2], 0.6f);
  std::uint32_t rgb0, rgb2;
  std::memcpy(&rgb0, pc.data().data() + 12, 4);
  std::memcpy(&rgb2, pc.data().data() + 44, 4);
  EXPECT_NE(rgb0, rgb2);  // each cluster its own colour
  EXPECT_EQ(rgb0 >> 24, 0u);
}

TEST(SensorConvert, MarkersCarryTheirPoseInTheOpticalFrame) {
  perception::FrameObservations o;
  o.camera = "side";
  perception::MarkerCorners known, unknown;
  known.id = 2;
  unknown.id = 40;
  for (int i = 0; i < 4; ++i) known.corners[i] = {10.0 + i, 20.0}, unknown.corners[i] = {i, 1.0};
  o.detections = {known, unknown};
  perception::MarkerObservation mo;
  mo.camera = "side";
  mo.corners = known;
  mo.entry.id = 2;
  mo.entry.object = "red_cube";
  mo.pose.camera_from_marker.translation() = Eigen::Vector3d(0.01, 0.02, 0.5);
  mo.pose.reprojection_px = 0.3;
  o.markers = {mo};
  const auto m = markers_to_msg(100, {o}, header_of(0.1, "world"));
  ASSERT_EQ(m.markers().size(), 2u);
  EXPECT_EQ(m.tick(), 100u);
  EXPECT_TRUE(m.markers()[0].mapped());
  EXPECT_EQ(m.markers()[0].object_name(), "red_cube");
  EXPECT_EQ(m.markers()[0].position()[2], 0.5);
  EXPECT_EQ(m.markers()[0].orientation()[3], 1.0);
  EXPECT_EQ(m.markers()[0].corners()[2], 11.0);
  EXPECT_FALSE(m.markers()[1].mapped());
  EXPECT_EQ(m.markers()[1].camera(), "side");
}

}  // namespace
}  // namespace narrate::nodes
