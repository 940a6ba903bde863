// The one URDF validator: what a valid file is indexed as (links and joints in document order,
// with their lines), and each kind of mistake named with the file, the line and the element.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/bad_urdfs.hpp"
#include "narrate/core/error.hpp"
#include "narrate/urdf/validator.hpp"

namespace narrate {
namespace {

using ::testing::HasSubstr;

const std::string kPanda = std::string(NARRATE_SOURCE_DIR) + "/sim/robots/panda.urdf";

UrdfOrigin named(const std::string& source) {
  UrdfOrigin o;
  o.source = source;
  return o;
}

// The message validate_urdf throws for `xml`, or "" when it accepts it.
std::string rejection(const std::string& xml, const UrdfOrigin& origin = named("r.urdf")) {
  try {
    validate_urdf(xml, origin);
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

// A two-link robot with `joint` (its children) as the joint between them.
std::string two_links(const std::string& type, const std::string& joint_children) {
  return "<robot name='r'>\n<link name='a'/>\n<link name='b'/>\n<joint name='j' type='" + type +
         "'>\n<parent link='a'/><child link='b'/>\n" + joint_children + "\n</joint>\n</robot>";
}

TEST(UrdfValidator, IndexesThePandaInDocumentOrderWithLines) {
  const UrdfIndex index = validate_urdf(read_text_file(kPanda), UrdfOrigin::of_file(kPanda));
  ASSERT_EQ(index.links.size(), 13u);
  EXPECT_EQ(index.links.front().name, "panda_link0");
  EXPECT_EQ(index.root_link, "panda_link0");
  ASSERT_EQ(index.joints.size(), 12u);
  EXPECT_EQ(index.joints.front().name, "panda_joint1");
  EXPECT_EQ(index.joint_line("panda_joint1"), 35);  // <joint name="panda_joint1" ...> in the file
  EXPECT_LT(index.link_line("panda_link0"), index.joint_line("panda_joint1"));
  EXPECT_EQ(index.joint_line("nothing"), 0);
  EXPECT_EQ(index.origin.base_dir, std::filesystem::path(kPanda).parent_path().string());
  EXPECT_EQ(index.message(7, "what"), kPanda + ":7: what");
  EXPECT_EQ(index.message(0, "what"), kPanda + ": what");
}

TEST(UrdfValidator, EveryBadPandaIsNamedWithTheLine) {
  const std::string panda = read_text_file(kPanda);
  for (const auto& bad : testing::bad_urdfs(panda)) {
    ASSERT_NE(bad.xml, panda) << bad.name << ": the edit no longer matches panda.urdf";
    const std::string m = rejection(bad.xml, named("bad.urdf"));
    EXPECT_THAT(m, ::testing::MatchesRegex("bad\\.urdf:[0-9]+: .*")) << bad.name;
    for (const auto& f : bad.fragments) EXPECT_THAT(m, HasSubstr(f)) << bad.name;
  }
}

TEST(UrdfValidator, UnknownElementsAreNamedWhereTheyStand) {
  EXPECT_EQ(
      rejection(two_links("revolute", "<limits lower='0' upper='1' effort='1' velocity='1'/>")),
      "r.urdf:6: joint 'j': unknown element <limits> (expected origin, parent, child, axis, "
      "calibration, dynamics, limit, mimic, safety_controller)");
  EXPECT_THAT(rejection("<robot name='r'>\n<lnk name='a'/>\n<link name='a'/></robot>"),
              ::testing::StartsWith("r.urdf:2: <robot>: unknown element <lnk>"));
  EXPECT_THAT(rejection("<robot name='r'><link name='a'><visual><origin/><geometry><box "
                        "size='1 1 1'/></geometry><colour/></visual></link></robot>"),
              HasSubstr("link 'a' visual[0]: unknown element <colour>"));
  EXPECT_THAT(rejection("<robot name='r'><link name='a'><visual><geometry><box size='1 1 1'/>"
                        "<sphere radius='1'/></geometry></visual></link></robot>"),
              HasSubstr("<geometry> holds more than one shape"));
  EXPECT_THAT(rejection("<robt name='r'/>"), HasSubstr("the root element must be <robot>"));
  // Extensions are left to whoever defines them.
  EXPECT_EQ(rejection("<robot name='r' xmlns:xacro='x'><link name='a'/><gazebo/><transmission/>"
                      "<xacro:property name='p' value='1'/></robot>"),
            "");
}

TEST(UrdfValidator, LimitsAsTheFormatRequiresThem) {
  EXPECT_THAT(rejection(two_links("revolute", "")), HasSubstr("a revolute joint needs a <limit>"));
  EXPECT_THAT(
      rejection(two_links("prismatic", "<limit lower='1' upper='0' effort='1' velocity='1'/>")),
      HasSubstr("limit lower 1 > upper 0"));
  EXPECT_THAT(rejection(two_links("revolute", "<limit lower='0' upper='1' velocity='1'/>")),
              HasSubstr("lacks the attribute 'effort'"));
  EXPECT_THAT(
      rejection(two_links("revolute", "<limit lower='0' upper='1' effort='-1' velocity='1'/>")),
      HasSubstr("limit effort must be >= 0"));
  // A continuous joint needs none; an effort of 0 is the format's "not limited".
  EXPECT_EQ(rejection(two_links("continuous", "")), "");
  EXPECT_EQ(
      rejection(two_links("revolute", "<limit lower='0' upper='1' effort='0' velocity='0'/>")), "");
  EXPECT_THAT(rejection(two_links("floating", "")), HasSubstr("'floating' is not supported"));
  EXPECT_THAT(rejection(two_links("fixed", "<axis xyz='0 0 0'/>")),
              HasSubstr("axis must not be zero"));
}

TEST(UrdfValidator, BrokenTreesAreNamed) {
  EXPECT_THAT(rejection("<robot name='r'><link name='a'/><link name='b'/><link name='c'/>"
                        "<joint name='j' type='fixed'><parent link='a'/><child link='b'/></joint>"
                        "</robot>"),
              HasSubstr("link 'c' is not connected"));
  EXPECT_THAT(rejection("<robot name='r'><link name='a'/><link name='b'/>"
                        "<joint name='j' type='fixed'><parent link='a'/><child link='b'/></joint>"
                        "<joint name='k' type='fixed'><parent link='b'/><child link='a'/></joint>"
                        "</robot>"),
              HasSubstr("the links form a loop"));
  EXPECT_THAT(rejection("<robot name='r'><link name='a'/><link name='b'/>"
                        "<joint name='j' type='fixed'><parent link='a'/><child link='b'/></joint>"
                        "<joint name='k' type='fixed'><parent link='a'/><child link='b'/></joint>"
                        "</robot>"),
              HasSubstr("link 'b' already has a parent joint 'j'"));
  EXPECT_THAT(rejection("<robot name='r'><link name='a'/><link name='a'/></robot>"),
              HasSubstr("link 'a' is defined twice"));
}

TEST(UrdfValidator, MeshesAreFoundRelativeInPackagesAndOnPackagePaths) {
  const auto dir = std::filesystem::temp_directory_path() / "narrate_urdf_meshes";
  std::filesystem::create_directories(dir / "my_robot" / "urdf");
  std::filesystem::create_directories(dir / "share" / "other" / "meshes");
  std::ofstream(dir / "my_robot" / "part.stl") << "solid x\nendsolid x\n";
  std::ofstream(dir / "share" / "other" / "meshes" / "hand.stl") << "solid x\nendsolid x\n";
  UrdfOrigin origin;
  origin.base_dir = (dir / "my_robot" / "urdf").string();
  origin.package_paths = {(dir / "share").string()};
  EXPECT_EQ(resolve_urdf_mesh("../part.stl", origin, nullptr),
            (dir / "my_robot" / "urdf" / "../part.stl").string());
  EXPECT_EQ(resolve_urdf_mesh("package://my_robot/part.stl", origin, nullptr),
            (dir / "my_robot" / "part.stl").string());
  EXPECT_EQ(resolve_urdf_mesh("package://other/meshes/hand.stl", origin, nullptr),
            (dir / "share" / "other" / "meshes" / "hand.stl").string());
  std::string looked;
  EXPECT_EQ(resolve_urdf_mesh("missing.stl", origin, &looked), "");
  EXPECT_EQ(looked, (dir / "my_robot" / "urdf" / "missing.stl").string());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace narrate
