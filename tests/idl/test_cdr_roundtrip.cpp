// Every IDL type survives CDR serialization through its generated TopicDataType unchanged,
// and a truncated payload is refused rather than read past its end.

#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <narrate_msgs/FormulationPubSubTypes.h>
#include <narrate_msgs/RobotStatePubSubTypes.h>
#include <narrate_msgs/SceneStatePubSubTypes.h>
#include <narrate_msgs/TrajectoryPubSubTypes.h>

namespace {

using namespace narrate::msg;

template <class T, class PubSub>
T round_trip(T& original) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&original)());
  EXPECT_TRUE(type.serialize(&original, &payload));
  EXPECT_GT(payload.length, 0u);
  T copy;
  EXPECT_TRUE(type.deserialize(&payload, &copy));
  return copy;
}

FrameHeader header(int sec) {
  FrameHeader h;
  h.stamp().sec(sec);
  h.stamp().nanosec(250000000u);
  h.frame_id("world");
  return h;
}

Vector3 v3(double x, double y, double z) {
  Vector3 v;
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
  s.ee_pose().position(v3(0.5, 0.1, 0.3));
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

}  // namespace
