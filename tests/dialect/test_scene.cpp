// SCENE.json parsing: defaults, every value written and read back (geometry included), and clear
// errors naming the bad element.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/geometry_scene.hpp"
#include "narrate/core/error.hpp"
#include "narrate/core/scene_json.hpp"

namespace narrate {
namespace {

using ::testing::HasSubstr;

std::string error_of(const std::string& text) {
  try {
    parse_scene_json(text, "scene.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

TEST(SceneJson, ParsesTheContractFormat) {
  const auto s = parse_scene_json(R"J({"t": 2.0,
    "robots": [{"name": "", "x": [0.3, 0.0, 0.2], "psi": 0.1}],
    "objects": [{"name": "blue_cube", "position": [0.5, 0.0, 0.02], "size": 0.04, "psi": 0.0}]})J");
  EXPECT_DOUBLE_EQ(s.t, 2.0);
  ASSERT_EQ(s.arms.size(), 1u);
  EXPECT_EQ(s.arms[0].x0, s.arms[0].position);  // x0 defaults to x
  ASSERT_NE(s.object("blue_cube"), nullptr);
  const auto back = parse_scene_json(scene_to_json(s));
  EXPECT_EQ(back.objects[0].position, s.objects[0].position);
}

TEST(SceneJson, EveryValueRoundTrips) {
  const SceneState s = testing::geometry_scene();
  const SceneState back = parse_scene_json(scene_to_json(s), "written");
  EXPECT_EQ(back.t, s.t);
  ASSERT_EQ(back.arms.size(), s.arms.size());
  for (std::size_t i = 0; i < s.arms.size(); ++i) {
    const ArmState &a = s.arms[i], &b = back.arms[i];
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.position, a.position);
    EXPECT_EQ(b.psi, a.psi);
    EXPECT_EQ(b.x0, a.x0);
    EXPECT_EQ(b.velocity, a.velocity);
    EXPECT_EQ(b.gripper_width, a.gripper_width);
    EXPECT_EQ(b.hand, a.hand);
  }
  ASSERT_EQ(back.objects.size(), s.objects.size());
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    const ObjectState &a = s.objects[i], &b = back.objects[i];
    SCOPED_TRACE(a.name);
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.position, a.position);
    EXPECT_EQ(b.size, a.size);
    EXPECT_EQ(b.psi, a.psi);
    EXPECT_EQ(b.orientation, a.orientation);
    EXPECT_EQ(b.parent, a.parent);
    EXPECT_EQ(b.geometry, a.geometry);
  }
  // The accessors the planner's rules read.
  ASSERT_NE(back.find("pan"), nullptr);
  EXPECT_EQ(back.find("pan")->geometry.rim_height, 0.051);
  EXPECT_EQ(back.frames_of("pan"), std::vector<std::string>{"pan_handle"});
}

TEST(SceneJson, GeometryIsOptionalAndChecked) {
  const std::string robot = R"J("robots": [{"x": [0, 0, 0]}])J";
  const auto with = [&](const std::string& object) {
    return "{" + robot + R"J(, "objects": [{"name": "pan", "position": [0, 0, 0], "size": 0.2)J" +
           object + "}]}";
  };
  EXPECT_FALSE(parse_scene_json(with("")).objects[0].geometry.described());
  EXPECT_EQ(parse_scene_json(with(R"J(, "geometry": {"rim_height": 0.05})J"))
                .objects[0]
                .geometry.rim_height,
            0.05);
  EXPECT_THAT(error_of(with(R"J(, "geometry": {"rim": 0.05})J")),
              HasSubstr("objects[0].geometry: unknown key \"rim\""));
  EXPECT_THAT(error_of(with(R"J(, "geometry": {"rim_height": -0.05})J")),
              HasSubstr("objects[0].geometry.rim_height: must be >= 0"));
  EXPECT_THAT(error_of(with(R"J(, "geometry": {"box": {"centre": [0, 0, 0]}})J")),
              HasSubstr("objects[0].geometry.box.half_extents: missing"));
  EXPECT_THAT(error_of(with(R"J(, "geometry": {"basin": {"half_extents": [0.1, -0.1, 0.1]}})J")),
              HasSubstr("objects[0].geometry.basin.half_extents: must be >= 0"));
  EXPECT_THAT(error_of(with(R"J(, "geometry": {"inner_radius": 0.2, "outer_radius": 0.1})J")),
              HasSubstr("objects[0].geometry.inner_radius: must not exceed outer_radius"));
  EXPECT_THAT(error_of(with(R"J(, "parent": "stove")J")),
              HasSubstr("objects[0].parent: \"stove\" is no other object of the scene"));
  EXPECT_THAT(error_of(with(R"J(, "parent": "pan")J")), HasSubstr("objects[0].parent"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0, 0], "hand": {"half_extents": [0, 0]}}]})J"),
              HasSubstr("robots[0].hand.half_extents: expected an array of 3 numbers"));
}

TEST(SceneJson, ErrorsNameTheElement) {
  EXPECT_THAT(error_of("{"), HasSubstr("scene.json: not valid JSON"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0]}]})J"),
              HasSubstr("robots[0].x: expected an array of 3 numbers, found an array of 2"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0, "a"]}]})J"),
              HasSubstr("robots[0].x[2]: expected a number"));
  EXPECT_THAT(error_of(R"J({"robots": [{"name": "middle", "x": [0, 0, 0]}]})J"),
              HasSubstr("\"left\" or \"right\""));
  EXPECT_THAT(
      error_of(
          R"J({"robots": [{"x": [0, 0, 0]}], "objects": [{"name": "c", "position": [0, 0, 0], "size": -1}]})J"),
      HasSubstr("objects[0].size: must be > 0"));
  EXPECT_THAT(
      error_of(
          R"J({"robots": [{"x": [0, 0, 0]}], "objects": [{"name": "x", "position": [0, 0, 0], "size": 1}]})J"),
      HasSubstr("reserved name"));
  EXPECT_THAT(
      error_of(
          R"J({"robots": [{"x": [0, 0, 0]}], "objects": [{"name": "a b", "position": [0, 0, 0], "size": 1}]})J"),
      HasSubstr("must be an identifier"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0, 0], "colour": 1}]})J"),
              HasSubstr("unknown key \"colour\""));
  EXPECT_THAT(error_of(R"J({"robots": []})J"), HasSubstr("at least one robot"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0, 0]}, {"name": "left", "x": [0, 0, 0]}]})J"),
              HasSubstr("cannot be combined"));
}

}  // namespace
}  // namespace narrate
