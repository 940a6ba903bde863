// SCENE.json parsing: defaults, and clear errors naming the bad element.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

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

TEST(SceneJson, ErrorsNameTheElement) {
  EXPECT_THAT(error_of("{"), HasSubstr("scene.json: not valid JSON"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0]}]})J"),
              HasSubstr("robots[0].x: expected an array of 3 numbers, found an array of 2"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0, "a"]}]})J"), HasSubstr("robots[0].x[2]: expected a number"));
  EXPECT_THAT(error_of(R"J({"robots": [{"name": "middle", "x": [0, 0, 0]}]})J"),
              HasSubstr("\"left\" or \"right\""));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0, 0]}], "objects": [{"name": "c", "position": [0, 0, 0], "size": -1}]})J"),
              HasSubstr("objects[0].size: must be > 0"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0, 0]}], "objects": [{"name": "x", "position": [0, 0, 0], "size": 1}]})J"),
              HasSubstr("reserved name"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0, 0]}], "objects": [{"name": "a b", "position": [0, 0, 0], "size": 1}]})J"),
              HasSubstr("must be an identifier"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0, 0], "colour": 1}]})J"), HasSubstr("unknown key \"colour\""));
  EXPECT_THAT(error_of(R"J({"robots": []})J"), HasSubstr("at least one robot"));
  EXPECT_THAT(error_of(R"J({"robots": [{"x": [0, 0, 0]}, {"name": "left", "x": [0, 0, 0]}]})J"),
              HasSubstr("cannot be combined"));
}

}  // namespace
}  // namespace narrate
