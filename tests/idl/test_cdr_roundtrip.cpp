// Every IDL type survives CDR serialization through its generated TopicDataType unchanged,
// and a truncated payload is refused rather than read past its end.

#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>

#include <narrate_msgs/FormulationPubSubTypes.h>
#include <narrate_msgs/PerceptionPubSubTypes.h>
#include <narrate_msgs/RobotStatePubSubTypes.h>
#include <narrate_msgs/SceneStatePubSubTypes.h>
#include <narrate_msgs/SensorPubSubTypes.h>
#include <narrate_msgs/TrajectoryPubSubTypes.h>
#include <cstring>

namespace {

using namespace narrate_msgs::msg;
using geometry_msgs::msg::Point;
using geometry_msgs::msg::Vector3;
using std_msgs::msg::Header;

template <class T, class PubSub>
T round_trip(T& original) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(
      type.getSerializedSizeProvider(&original)());
  EXPECT_TRUE(type.serialize(&original, &payload));
  EXPECT_GT(payload.length, 0u);
  T copy;
  EXPECT_TRUE(type.deserialize(&payload, &copy));
  return copy;
}

Header header(int sec) {
  Header h;
  h.stamp().sec(sec);
  h.stamp().nanosec(250000000u);
  h.frame_id("world");
  return h;
}

template <class V = Vector3>
V v3(double x, double y, double z) {
  V v;
  v.x(x);
  v.y(y);
  v.z(z);
  return v;
}

TEST(IdlCdr, RobotState) {
  RobotState s;
  s.header(header(12));
  s.arm("left");
  s.joint_positions({0.1, -0.2, 0.3, -1.5, 0.0, 1.6, 0.8, 0.04, 0.04});
  s.joint_velocities(std::vector<double>(9, 0.5));
  s.joint_torques(std::vector<double>(9, -2.0));
  s.ee_pose().position(v3<Point>(0.5, 0.1, 0.3));
  s.ee_pose().orientation().w(1.0);
  s.ee_linear_velocity(v3(0.01, 0.0, -0.02));
  s.ee_yaw(0.7);
  s.gripper_width(0.035);
  s.grasp(GRASP_HOLDING);
  EXPECT_EQ((round_trip<RobotState, RobotStatePubSubType>(s)), s);
}

TEST(IdlCdr, SceneState) {
  SceneState s;
  s.header(header(3));
  s.source(SOURCE_ESTIMATED);
  for (const char* name : {"blue_cube", "red_cube", "pan"}) {
    ObjectState o;
    o.name(name);
    o.position(v3(0.4, 0.1, 0.02));
    o.orientation().z(0.38268343236);
    o.orientation().w(0.92387953251);
    o.size(0.04);
    o.yaw(0.785398);
    s.objects().push_back(o);
  }
  EXPECT_EQ((round_trip<SceneState, SceneStatePubSubType>(s)), s);
}

TEST(IdlCdr, Formulation) {
  Formulation f;
  f.header(header(40));
  f.tick(350);
  f.formulation_id(7);
  f.task_text("move the gripper above the blue cube");
  f.objective("ca.norm_2(x - blue_cube.position)**2");
  f.inequality_constraints({"0.04 - ca.norm_2(x - red_cube.position)"});
  f.arms({""});
  f.x0({v3(0.3, 0.0, 0.4)});
  EXPECT_EQ((round_trip<Formulation, FormulationPubSubType>(f)), f);
}

TEST(IdlCdr, Trajectory) {
  Trajectory t;
  t.header(header(41));
  t.formulation_id(7);
  t.dt(0.05);
  for (const char* arm : {"left", "right"}) {
    ArmTrajectory a;
    a.arm(arm);
    for (int k = 0; k < 15; ++k) {
      a.positions().push_back(v3(0.3 + 0.01 * k, 0.1, 0.2));
      a.yaws().push_back(0.01 * k);
      a.velocities().push_back(v3(0.2, 0.0, 0.0));
      a.yaw_rates().push_back(0.2);
    }
    t.arms().push_back(a);
  }
  t.objective(0.0123);
  t.objective_delta(-0.001);
  t.status(SOLVE_OPTIMAL);
  t.iterations(4);
  t.solve_time_s(0.0013);
  t.hold(false);
  EXPECT_EQ((round_trip<Trajectory, TrajectoryPubSubType>(t)), t);
}

TEST(IdlCdr, TruncatedPayloadIsRefused) {
  SceneState s;
  ObjectState o;
  o.name("a_rather_long_object_name");
  s.objects().push_back(o);
  SceneStatePubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&s)());
  ASSERT_TRUE(type.serialize(&s, &payload));
  payload.length = 12;  // cut the sample short
  SceneState copy;
  EXPECT_FALSE(type.deserialize(&payload, &copy));
}

// ---- ROS 2 types (sensor_msgs and what they use) -------------------------------------------

std_msgs::msg::Header ros_header(const std::string& frame) {
  std_msgs::msg::Header h;
  h.stamp().sec(3);
  h.stamp().nanosec(100000000u);
  h.frame_id(frame);
  return h;
}

TEST(IdlCdr, ImageOfAFullColourFrame) {
  sensor_msgs::msg::Image im;
  im.header(ros_header("front_color_optical_frame"));
  im.height(480);
  im.width(640);
  im.encoding("rgb8");
  im.is_bigendian(0);
  im.step(640 * 3);
  im.data().resize(640 * 480 * 3);
  for (std::size_t i = 0; i < im.data().size(); ++i) im.data()[i] = static_cast<uint8_t>(i * 7);
  const auto copy = round_trip<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>(im);
  EXPECT_EQ(copy, im);
  EXPECT_EQ(copy.data().size(), 921600u);
}

// The fields lie on the wire in ROS 2's order: stamp.sec, stamp.nanosec, frame_id, height,
// width, encoding, is_bigendian, step, data (CDR little endian after the 4-byte encapsulation).
TEST(IdlCdr, ImageFieldsAreInRos2Order) {
  sensor_msgs::msg::Image im;
  im.header(ros_header("cam"));  // "cam\0": 4 bytes, so no padding follows
  im.height(2);
  im.width(3);
  im.encoding("mono8");  // "mono8\0": 6 bytes
  im.is_bigendian(1);
  im.step(3);
  im.data({1, 2, 3, 4, 5, 6});
  sensor_msgs::msg::ImagePubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&im)());
  ASSERT_TRUE(type.serialize(&im, &payload));
  const uint8_t* b = payload.data + 4;
  auto u32 = [&](int at) {
    uint32_t v;
    std::memcpy(&v, b + at, 4);
    return v;
  };
  EXPECT_EQ(u32(0), 3u);          // stamp.sec
  EXPECT_EQ(u32(4), 100000000u);  // stamp.nanosec
  EXPECT_EQ(u32(8), 4u);          // frame_id length with its terminating zero
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b + 12)), "cam");
  EXPECT_EQ(u32(16), 2u);  // height
  EXPECT_EQ(u32(20), 3u);  // width
  EXPECT_EQ(u32(24), 6u);  // encoding length
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b + 28)), "mono8");
  EXPECT_EQ(b[34], 1u);    // is_bigendian
  EXPECT_EQ(u32(36), 3u);  // step, aligned to 4
  EXPECT_EQ(u32(40), 6u);  // data length
  EXPECT_EQ(b[44], 1u);
  EXPECT_EQ(b[49], 6u);
}

TEST(IdlCdr, CameraInfo) {
  sensor_msgs::msg::CameraInfo ci;
  ci.header(ros_header("side_color_optical_frame"));
  ci.height(480);
  ci.width(640);
  ci.distortion_model("plumb_bob");
  ci.d({0.1, -0.05, 0.0, 0.0, 0.01});
  ci.k({625, 0, 319.5, 0, 625, 239.5, 0, 0, 1});
  ci.r({1, 0, 0, 0, 1, 0, 0, 0, 1});
  ci.p({625, 0, 319.5, 0, 0, 625, 239.5, 0, 0, 0, 1, 0});
  ci.binning_x(1);
  ci.roi().width(640);
  ci.roi().do_rectify(true);
  EXPECT_EQ((round_trip<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>(ci)),
            ci);
}

TEST(IdlCdr, PointCloud2WithRosDatatypeConstants) {
  namespace pf = sensor_msgs::msg::PointField_Constants;
  EXPECT_EQ(pf::INT8, 1);
  EXPECT_EQ(pf::UINT16, 4);
  EXPECT_EQ(pf::FLOAT32, 7);
  EXPECT_EQ(pf::FLOAT64, 8);
  sensor_msgs::msg::PointCloud2 pc;
  pc.header(ros_header("world"));
  pc.height(1);
  pc.width(2);
  for (const char* name : {"x", "y", "z", "rgb"}) {
    sensor_msgs::msg::PointField f;
    f.name(name);
    f.offset(static_cast<uint32_t>(4 * pc.fields().size()));
    f.datatype(pf::FLOAT32);
    f.count(1);
    pc.fields().push_back(f);
  }
  pc.point_step(16);
  pc.row_step(32);
  pc.data(std::vector<uint8_t>(32, 9));
  pc.is_dense(true);
  EXPECT_EQ(
      (round_trip<sensor_msgs::msg::PointCloud2, sensor_msgs::msg::PointCloud2PubSubType>(pc)), pc);
}

TEST(IdlCdr, MarkerDetections) {
  MarkerDetections m;
  m.header(ros_header("world"));
  m.tick(1200);
  MarkerDetection d;
  d.camera("front");
  d.id(2);
  d.corners({1, 2, 3, 4, 5, 6, 7, 8});
  d.mapped(true);
  d.object_name("red_cube");
  d.position({0.01, -0.02, 0.6});
  d.orientation({0, 0, 0, 1});
  d.reprojection_px(0.4);
  m.markers().push_back(d);
  EXPECT_EQ((round_trip<MarkerDetections, MarkerDetectionsPubSubType>(m)), m);
}

// Types travel by the names rmw_fastrtps gives them, so that ROS 2 nodes match our topics.
TEST(IdlCdr, TypesRegisterUnderTheirRos2WireNames) {
  EXPECT_EQ(std::string(sensor_msgs::msg::ImagePubSubType().getName()),
            "sensor_msgs::msg::dds_::Image_");
  EXPECT_EQ(std::string(sensor_msgs::msg::CameraInfoPubSubType().getName()),
            "sensor_msgs::msg::dds_::CameraInfo_");
  EXPECT_EQ(std::string(sensor_msgs::msg::PointCloud2PubSubType().getName()),
            "sensor_msgs::msg::dds_::PointCloud2_");
  EXPECT_EQ(std::string(RobotStatePubSubType().getName()), "narrate_msgs::msg::dds_::RobotState_");
  EXPECT_EQ(std::string(TrajectoryPubSubType().getName()), "narrate_msgs::msg::dds_::Trajectory_");
}

}  // namespace
