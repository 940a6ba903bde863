// The scene's objects through the IDL samples the participants exchange (the scene sample and
// the decision), serialized and read back: every value, geometry included, arrives unchanged.

#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <narrate_msgs/EpisodePubSubTypes.h>

#include "common/geometry_scene.hpp"
#include "convert.hpp"

namespace narrate {
namespace {

template <class T, class PubSub>
T over_the_wire(T& original) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(
      type.getSerializedSizeProvider(&original)());
  EXPECT_TRUE(type.serialize(&original, &payload));
  T copy;
  EXPECT_TRUE(type.deserialize(&payload, &copy));
  return copy;
}

void expect_same_objects(const std::vector<ObjectState>& a, const std::vector<ObjectState>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE(a[i].name);
    EXPECT_EQ(b[i].name, a[i].name);
    EXPECT_EQ(b[i].position, a[i].position);
    EXPECT_EQ(b[i].orientation, a[i].orientation);
    EXPECT_EQ(b[i].size, a[i].size);
    EXPECT_EQ(b[i].psi, a[i].psi);
    EXPECT_EQ(b[i].parent, a[i].parent);
    EXPECT_EQ(b[i].geometry, a[i].geometry);
  }
}

TEST(SceneConversion, ObjectsRoundTripThroughTheSceneSample) {
  const SceneState s = testing::geometry_scene();
  narrate_msgs::msg::SceneSample m = nodes::to_msg(7, s.objects);
  const narrate_msgs::msg::SceneSample wire =
      over_the_wire<narrate_msgs::msg::SceneSample, narrate_msgs::msg::SceneSamplePubSubType>(m);
  expect_same_objects(s.objects, nodes::from_msg(wire));
}

TEST(SceneConversion, TheDecisionCarriesTheSceneItWasMadeOn) {
  const SceneState s = testing::geometry_scene();
  episode::Decision d;
  d.arms.resize(s.arms.size());
  narrate_msgs::msg::Decision m = nodes::to_msg(50, s.t, d, s);
  const SceneState back = nodes::scene_from_msg(
      over_the_wire<narrate_msgs::msg::Decision, narrate_msgs::msg::DecisionPubSubType>(m));
  expect_same_objects(s.objects, back.objects);
  ASSERT_EQ(back.arms.size(), s.arms.size());
  EXPECT_EQ(back.arms[1].position, s.arms[1].position);
}

}  // namespace
}  // namespace narrate
