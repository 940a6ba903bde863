// The scene description the prompts carry, read back by the offline planner: every value it
// writes comes back (to the precision it is written with), geometry and limits included.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/geometry_scene.hpp"
#include "narrate/language/scene_description.hpp"
#include "offline/rules.hpp"

namespace narrate::language {
namespace {

using ::testing::HasSubstr;

constexpr double kPosition = 5e-4;  // positions and sizes are written to the millimetre
constexpr double kYaw = 5e-3;       // yaws to 0.01 rad
constexpr double kShape = 5e-5;     // geometry to 0.1 mm

void expect_near(const Vec3& a, const Vec3& b, double tol, const std::string& what) {
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), tol)
      << what << ": " << a.transpose() << " vs " << b.transpose();
}

void expect_near(const Box& a, const Box& b, const std::string& what) {
  expect_near(a.centre, b.centre, kShape, what + " centre");
  expect_near(a.half_extents, b.half_extents, kShape, what + " half extents");
}

SceneFacts facts_of(const SceneState& s) {
  return {&s, {"holding sponge", "closed, empty"}, MotionLimits{0.2, 1.0}};
}

TEST(SceneDescription, EveryValueReadsBack) {
  const SceneState s = testing::geometry_scene();
  const std::string text = describe_scene(facts_of(s));
  const offline::SceneText back = offline::parse_scene_text(text);
  ASSERT_EQ(back.objects.size(), s.objects.size()) << text;
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    const ObjectState& a = s.objects[i];
    const offline::TextObject& b = back.objects[i];
    SCOPED_TRACE(a.name);
    EXPECT_EQ(b.name, a.name);
    expect_near(b.position, a.position, kPosition, "position");
    EXPECT_NEAR(b.size, a.size, kPosition);
    EXPECT_NEAR(b.psi, a.psi, kYaw);
    EXPECT_EQ(b.parent, a.parent);
    expect_near(b.geometry.box, a.geometry.box, "box");
    expect_near(b.geometry.basin, a.geometry.basin, "basin");
    EXPECT_NEAR(b.geometry.rim_height, a.geometry.rim_height, kShape);
    EXPECT_NEAR(b.geometry.floor_height, a.geometry.floor_height, kShape);
    EXPECT_NEAR(b.geometry.inner_radius, a.geometry.inner_radius, kShape);
    EXPECT_NEAR(b.geometry.outer_radius, a.geometry.outer_radius, kShape);
  }
  ASSERT_EQ(back.robots.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.robots[i].name, s.arms[i].name);
    expect_near(back.robots[i].position, s.arms[i].position, kPosition, "gripper");
    EXPECT_NEAR(back.robots[i].yaw, s.arms[i].psi, kYaw);
    expect_near(back.robots[i].hand, s.arms[i].hand, "hand");
  }
  // A gripper state with a comma in it is read whole.
  EXPECT_EQ(back.robots[0].gripper, "holding sponge");
  EXPECT_EQ(back.robots[1].gripper, "closed, empty");
  EXPECT_EQ(back.limits, (MotionLimits{0.2, 1.0}));
  // The accessor the rules read.
  ASSERT_NE(back.find("pan"), nullptr);
  EXPECT_NEAR(back.find("pan")->geometry.rim_height, 0.051, kShape);
}

TEST(SceneDescription, SaysTheGeometryAndLimitsInWords) {
  const SceneState s = testing::geometry_scene();
  const std::string text = describe_scene(facts_of(s));
  EXPECT_THAT(text,
              HasSubstr("- pan: [-0.041, -0.331, 0.000], size 0.240, psi 1.57; half extents "
                        "[0.183, 0.12, 0.0255] centred at [-0.063, 0, 0.0255]; rim height "
                        "0.051; floor height 0.006; inner radius 0.114; outer radius 0.12\n"));
  EXPECT_THAT(text, HasSubstr("- pan_handle: [-0.041, -0.109, 0.030], size 0.022, psi -1.57; frame "
                              "of pan\n"));
  EXPECT_THAT(text,
              HasSubstr("; basin half extents [0.14, 0.16, 0.075] centred at [0, 0, -0.075]"));
  EXPECT_THAT(text,
              HasSubstr("- left gripper at [0.412, 0.287, 0.153], yaw 0.37, holding sponge; "
                        "hand half extents [0.03, 0.1, 0.0265] centred at [0, 0, -0.0719]\n"));
  EXPECT_THAT(text, HasSubstr("Speed limit: 0.2 m/s per axis of each gripper; yaw rate limit: 1 "
                              "rad/s"));
}

TEST(SceneDescription, OldAndBareDescriptionsStillRead) {
  // Without geometry, limits or yaw (the form the first prompts showed).
  const offline::SceneText s = offline::parse_scene_text(
      "Objects:\n- red_cube: [0.420, 0.080, 0.020], size 0.040, psi 0.10\nRobots:\n"
      "- left gripper at [0.550, 0.200, 0.060], holding pan_handle_left\n"
      "- right gripper at [0.550, -0.200, 0.060], yaw 0.50, open\n");
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_FALSE(s.objects[0].geometry.described());
  EXPECT_EQ(s.objects[0].parent, "");
  ASSERT_EQ(s.robots.size(), 2u);
  EXPECT_EQ(s.robots[0].gripper, "holding pan_handle_left");
  EXPECT_EQ(s.robots[1].gripper, "open");
  EXPECT_DOUBLE_EQ(s.robots[1].yaw, 0.5);
  EXPECT_FALSE(s.robots[0].hand.described());
  EXPECT_EQ(s.limits, MotionLimits{});
  // No limits told: no limits line.
  const SceneState scene = testing::geometry_scene();
  EXPECT_THAT(describe_scene({&scene, {}, {}}), ::testing::Not(HasSubstr("limit")));
}

}  // namespace
}  // namespace narrate::language
