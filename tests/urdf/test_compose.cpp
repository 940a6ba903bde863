// The cell's URDF: several robots under one `world` link, their names prefixed, each placed at
// its pose; texts that are not URDF and names that collide refused.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "narrate/core/error.hpp"
#include "narrate/urdf/compose.hpp"
#include "narrate/urdf/validator.hpp"

namespace narrate {
namespace {

using ::testing::HasSubstr;

const std::string kPanda = std::string(NARRATE_SOURCE_DIR) + "/sim/robots/panda.urdf";

// A two-link robot whose link 'b' hangs from 'a' by revolute joint 'j', painted with a material
// the robot defines.
const std::string kSmall =
    "<robot name='small'>\n<material name='blue'><color rgba='0 0 1 1'/></material>\n"
    "<link name='a'><visual><geometry><box size='1 1 1'/></geometry>"
    "<material name='blue'/></visual></link>\n<link name='b'/>\n"
    "<joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
    "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint>\n"
    "<transmission name='t'/>\n</robot>";

PlacedUrdf placed(const std::string& xml, const std::string& prefix, const std::string& source) {
  PlacedUrdf p;
  p.xml = xml;
  p.prefix = prefix;
  p.origin.source = source;
  return p;
}

std::vector<std::string> names(const std::vector<UrdfElement>& elements) {
  std::vector<std::string> out;
  for (const auto& e : elements) out.push_back(e.name);
  return out;
}

TEST(CellUrdf, TwoRobotsStandUnderOneWorldLinkWithTheirNamesPrefixed) {
  PlacedUrdf left = placed(kSmall, "left_", "left"), right = placed(kSmall, "right_", "right");
  right.position = {0.0, 1.0, 0.0};
  right.orientation = {0.0, 0.0, 0.70710678118654757, 0.70710678118654757};  // 90 deg about z
  const std::string xml = compose_cell_urdf("cell", {left, right});
  const UrdfIndex index = validate_urdf(xml, UrdfOrigin{});
  EXPECT_EQ(index.root_link, "world");
  EXPECT_THAT(names(index.links),
              ::testing::ElementsAre("world", "left_a", "left_b", "right_a", "right_b"));
  EXPECT_THAT(names(index.joints),
              ::testing::ElementsAre("left_j", "world_to_left_a", "right_j", "world_to_right_a"));
  EXPECT_THAT(xml, HasSubstr("<material name=\"right_blue\""));
  EXPECT_THAT(xml, HasSubstr("<child link=\"right_b\""));
  EXPECT_THAT(xml, HasSubstr("<origin xyz=\"0 1 0\" rpy=\"0 0 1.57079632679489"));
  EXPECT_THAT(xml, ::testing::Not(HasSubstr("transmission")));
}

TEST(CellUrdf, TheShippedPandaComposesAlone) {
  const std::string xml = compose_cell_urdf("cell", {placed(read_text_file(kPanda), "", "panda")});
  const UrdfIndex index = validate_urdf(xml, UrdfOrigin{});
  EXPECT_EQ(index.root_link, "world");
  EXPECT_GT(index.joint_line("world_to_panda_link0"), 0);
  EXPECT_GT(index.link_line("panda_hand_tcp"), 0);
}

TEST(CellUrdf, ATextThatIsNotAUrdfIsRefusedNamingItsRobot) {
  try {
    compose_cell_urdf("cell", {placed(kSmall, "left_", "left"),
                               placed("<robot name='x'><link name='a'>", "right_", "right")});
    FAIL() << "a broken URDF was composed";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::StartsWith("right:"));
  }
}

TEST(CellUrdf, RobotsWhoseNamesCollideAreRefused) {
  try {
    compose_cell_urdf("cell", {placed(kSmall, "", "one"), placed(kSmall, "", "two")});
    FAIL() << "two robots with the same link names were composed";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cell URDF 'cell'"));
    EXPECT_THAT(e.what(), HasSubstr("'a'"));
  }
  EXPECT_THROW(compose_cell_urdf("cell", {}), InputError);
}

TEST(AttachedUrdf, AGripperHangsFromTheArmsFlangeByAFixedJoint) {
  const std::string gripper =
      "<robot name='g'>\n<link name='palm'/>\n<link name='tip'/>\n"
      "<joint name='finger' type='prismatic'><parent link='palm'/><child link='tip'/>"
      "<limit lower='0' upper='0.04' effort='10' velocity='0.1'/></joint>\n</robot>";
  const std::string xml =
      attach_urdf(placed(kSmall, "", "arm"), "b", placed(gripper, "", "gripper"));
  const UrdfIndex index = validate_urdf(xml, UrdfOrigin{});
  EXPECT_EQ(index.root_link, "a");
  EXPECT_GT(index.joint_line("b_to_palm"), 0);
  EXPECT_GT(index.joint_line("finger"), 0);
  EXPECT_THAT(xml, HasSubstr("<robot name=\"small\""));
  EXPECT_THAT([&] { attach_urdf(placed(kSmall, "", "arm"), "flange", placed(gripper, "", "g")); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("arm: no link 'flange'")));
  EXPECT_THROW(attach_urdf(placed(kSmall, "", "arm"), "b", placed(kSmall, "", "again")), InputError)
      << "two links named 'a'";
}

}  // namespace
}  // namespace narrate
