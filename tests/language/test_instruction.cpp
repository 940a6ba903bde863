// The shared instruction reader on the paper's exact queries (narrate.tex §V and Fig. "Real World
// Examples"), the natural variations of each family, and bad instructions.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "narrate/core/instruction.hpp"

namespace narrate {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

const std::vector<std::string> kCubes = {"table", "blue_cube", "red_cube", "green_cube",
                                         "orange_cube"};
const std::vector<std::string> kClean = {"table", "pan", "pan_handle", "sponge"};
const std::vector<std::string> kWet = {"table",  "sink", "sink_basin",
                                       "sponge", "pan",  "pan_handle"};
const std::vector<std::string> kSteak = {
    "table", "stove", "stove_burner", "pan", "pan_handle_left", "pan_handle_right", "steak"};

Instruction cubes(const std::string& text) { return read_instruction(text, kCubes); }

// The message of the InstructionError `text` raises ("" when it reads).
std::string error_of(const std::string& text, const std::vector<std::string>& objects = kCubes) {
  try {
    read_instruction(text, objects);
  } catch (const InstructionError& e) {
    return e.what();
  }
  return "";
}

// ---- the paper's queries ---------------------------------------------------------------------

TEST(PaperQueries, Stack) {
  const Instruction i = cubes("stack all cubes on top of the blue one");
  EXPECT_EQ(i.family, TaskFamily::Stack);
  EXPECT_EQ(i.base, "blue_cube");
  EXPECT_THAT(i.on_top, ElementsAre("red_cube", "green_cube", "orange_cube"));
  EXPECT_THAT(i.keep, IsEmpty());
}

TEST(PaperQueries, Pyramid) {
  const Instruction i = cubes("build a pyramid with red and blue cube at the base");
  EXPECT_EQ(i.family, TaskFamily::Pyramid);
  EXPECT_THAT(i.pyramid_base, ElementsAre("red_cube", "blue_cube"));
  EXPECT_EQ(i.top, "");
  EXPECT_THAT(i.keep, IsEmpty());
}

TEST(PaperQueries, L) {
  const Instruction i = cubes("write the letter L flat on the table");
  EXPECT_EQ(i.family, TaskFamily::L);
  EXPECT_EQ(i.corner, "");
}

TEST(PaperQueries, Clean) {
  const Instruction i = read_instruction("clean the pan with the sponge", kClean);
  EXPECT_EQ(i.family, TaskFamily::Clean);
  EXPECT_EQ(i.object, "pan");
  EXPECT_EQ(i.tool, "sponge");
}

TEST(PaperQueries, MoveWet) {
  const Instruction i = read_instruction(
      "move the sponge to the sink with the left robot but since it's wet make sure not to drop "
      "water using the pan",
      kWet);
  EXPECT_EQ(i.family, TaskFamily::MoveWet);
  EXPECT_EQ(i.object, "sponge");
  EXPECT_EQ(i.destination, "sink");
  EXPECT_EQ(i.tool, "pan");
  EXPECT_EQ(i.arm, "left");
}

TEST(PaperQueries, CookSteak) {
  const Instruction i = read_instruction("cook the steak", kSteak);
  EXPECT_EQ(i.family, TaskFamily::CookSteak);
  EXPECT_EQ(i.object, "steak");
  EXPECT_EQ(i.destination, "");
  EXPECT_EQ(read_instruction("cook the steak on the burner", kSteak).destination, "stove_burner");
}

TEST(PaperQueries, RealWorldStackNamesACubeOurScenesLack) {
  EXPECT_EQ(error_of("make a stack of cubes on top of the yellow cube"),
            "there is no yellow cube in the scene; its cubes are blue, red, green and orange");
  // With a yellow cube in the scene it is a stack on it.
  const Instruction i = read_instruction("make a stack of cubes on top of the yellow cube",
                                         {"yellow_cube", "red_cube", "green_cube"});
  EXPECT_EQ(i.base, "yellow_cube");
  EXPECT_THAT(i.on_top, ElementsAre("red_cube", "green_cube"));
}

TEST(PaperQueries, RealWorldPyramidWithTopAndKeep) {
  const Instruction i = cubes(
      "build a pyramid with the green and blue cubes at the base and red cube at the top. keep "
      "the green cube at its original position");
  EXPECT_EQ(i.family, TaskFamily::Pyramid);
  EXPECT_THAT(i.pyramid_base, ElementsAre("green_cube", "blue_cube"));
  EXPECT_EQ(i.top, "red_cube");
  EXPECT_THAT(i.keep, ElementsAre("green_cube"));
  EXPECT_EQ(i.describe(), "pyramid: base green_cube and blue_cube, top red_cube; keep green_cube");
}

// ---- variations --------------------------------------------------------------------------------

TEST(Stacks, ListsWithCommasAndAnd) {
  const Instruction i = cubes("put the red, green and orange cubes on top of the blue cube");
  EXPECT_EQ(i.family, TaskFamily::Stack);
  EXPECT_EQ(i.base, "blue_cube");
  EXPECT_THAT(i.on_top, ElementsAre("red_cube", "green_cube", "orange_cube"));
  const Instruction two = cubes("stack the orange and red cubes on the green one");
  EXPECT_EQ(two.base, "green_cube");
  EXPECT_THAT(two.on_top, ElementsAre("orange_cube", "red_cube"));  // only those named
}

TEST(Stacks, EveryWayOfSayingIt) {
  for (const char* text :
       {"make a stack on the red one", "Stack everything on the RED cube",
        "stack the cubes onto the red block", "build a tower of cubes on top of the red cube",
        "stack the cubes on top of each other with the red cube at the bottom",
        "make a stack of cubes with red as the base", "pile all the cubes on red"}) {
    SCOPED_TRACE(text);
    const Instruction i = cubes(text);
    EXPECT_EQ(i.family, TaskFamily::Stack);
    EXPECT_EQ(i.base, "red_cube");
    EXPECT_THAT(i.on_top, ElementsAre("blue_cube", "green_cube", "orange_cube"));
  }
}

TEST(Stacks, AChainIsReadBottomFirst) {
  const Instruction i = cubes("stack the red cube on the green cube on the blue cube");
  EXPECT_EQ(i.base, "blue_cube");
  EXPECT_THAT(i.on_top, ElementsAre("green_cube", "red_cube"));
}

TEST(Stacks, WithoutABaseItSaysSo) {
  const Instruction i = cubes("stack all cubes");
  EXPECT_EQ(i.family, TaskFamily::Stack);
  EXPECT_EQ(i.base, "");
  EXPECT_THAT(i.on_top, IsEmpty());
  EXPECT_THAT(i.describe(), HasSubstr("on (not named)"));
}

TEST(Stacks, KeptCubesStayOut) {
  const Instruction i = cubes("stack the cubes on the blue one but keep the orange cube in place");
  EXPECT_EQ(i.base, "blue_cube");
  EXPECT_THAT(i.on_top, ElementsAre("red_cube", "green_cube"));
  EXPECT_THAT(i.keep, ElementsAre("orange_cube"));
}

TEST(Pairs, PutAndPlace) {
  const Instruction one = cubes("put the red cube on the blue cube");
  EXPECT_EQ(one.family, TaskFamily::Put);
  ASSERT_EQ(one.placements.size(), 1u);
  EXPECT_EQ(one.placements[0].object, "red_cube");
  EXPECT_EQ(one.placements[0].support, "blue_cube");
  EXPECT_EQ(one.base, "blue_cube");
  EXPECT_EQ(cubes("put the red cube on top of the orange one").base, "orange_cube");
  // Carried out bottom first: the green cube goes on the blue one before the red on the green.
  const Instruction two = cubes("place the red cube onto the green one and the green cube on blue");
  ASSERT_EQ(two.placements.size(), 2u);
  EXPECT_EQ(two.placements[0].object, "green_cube");
  EXPECT_EQ(two.placements[1].object, "red_cube");
  EXPECT_EQ(two.base, "blue_cube");
  const Instruction apart =
      cubes("put the red cube on the blue cube and the green cube on the orange cube");
  ASSERT_EQ(apart.placements.size(), 2u);
  EXPECT_EQ(apart.base, "");  // two columns
}

TEST(Pyramids, Variations) {
  const Instruction top =
      cubes("build a pyramid with green and orange at the base and blue on top");
  EXPECT_THAT(top.pyramid_base, ElementsAre("green_cube", "orange_cube"));
  EXPECT_EQ(top.top, "blue_cube");
  const Instruction keep = cubes(
      "build a pyramid with green and orange at the base, keep the orange cube at its original "
      "position");
  EXPECT_THAT(keep.pyramid_base, ElementsAre("green_cube", "orange_cube"));
  EXPECT_THAT(keep.keep, ElementsAre("orange_cube"));
  const Instruction of =
      cubes("make a pyramid with a base of red and green, with the blue cube as the top");
  EXPECT_THAT(of.pyramid_base, ElementsAre("red_cube", "green_cube"));
  EXPECT_EQ(of.top, "blue_cube");
  const Instruction dont = cubes(
      "build a pyramid with the red and blue cubes at the bottom without moving the blue cube");
  EXPECT_THAT(dont.pyramid_base, ElementsAre("red_cube", "blue_cube"));
  EXPECT_THAT(dont.keep, ElementsAre("blue_cube"));
  // Two cubes named without saying where: they are the base.
  EXPECT_THAT(cubes("build a pyramid with red and green").pyramid_base,
              ElementsAre("red_cube", "green_cube"));
  EXPECT_THAT(cubes("build a pyramid").pyramid_base, IsEmpty());
}

TEST(Letters, TheCornerCube) {
  EXPECT_EQ(cubes("write the letter L flat on the table with the orange cube at the corner").corner,
            "orange_cube");
  EXPECT_EQ(cubes("make an L-shape with red in the corner").corner, "red_cube");
  EXPECT_EQ(cubes("form an L shape, keep the green cube where it is").keep,
            std::vector<std::string>{"green_cube"});
}

TEST(Colours, AnyColourTheSceneHas) {
  const std::vector<std::string> objects = {"teal_cube", "light_blue_cube", "pink_cube"};
  const Instruction i =
      read_instruction("stack the pink and light blue cubes on the teal one", objects);
  EXPECT_EQ(i.base, "teal_cube");
  EXPECT_THAT(i.on_top, ElementsAre("pink_cube", "light_blue_cube"));
  EXPECT_EQ(error_of("stack all cubes on the red one", objects),
            "there is no red cube in the scene; its cubes are teal, light blue and pink");
  // A colour word on another object is no cube: the sponge is yellow.
  EXPECT_EQ(read_instruction("clean the pan with the yellow sponge", kClean).tool, "sponge");
}

// ---- bad instructions ----------------------------------------------------------------------

TEST(BadInstructions, SayWhatIsUnderstood) {
  EXPECT_THAT(error_of(""), HasSubstr("empty"));
  const std::string sandwich = error_of("make me a sandwich");
  EXPECT_THAT(sandwich, HasSubstr("\"make me a sandwich\""));
  EXPECT_THAT(sandwich, HasSubstr("stack all cubes on top of the blue one"));
  EXPECT_THAT(sandwich, HasSubstr("build a pyramid with red and blue cube at the base"));
  EXPECT_THAT(error_of("stack all cubes on top of the purple one"),
              HasSubstr("there is no purple cube in the scene; its cubes are blue, red"));
  EXPECT_THAT(error_of("put the yellow cube on the sponge", kClean),
              HasSubstr("it has no cubes (objects: table, pan, pan_handle, sponge)"));
}

TEST(BadInstructions, PyramidBasesThatAreNotTwo) {
  EXPECT_THAT(error_of("build a pyramid with the red cube at the base"),
              HasSubstr("names 1 cube(s) for the pyramid's base (red_cube); it has two"));
  EXPECT_THAT(error_of("build a pyramid with red, green and blue at the base"),
              HasSubstr("names 3 cube(s) for the pyramid's base"));
  EXPECT_THAT(error_of("build a pyramid of red, green and blue"),
              HasSubstr("without saying which two are at the base"));
  EXPECT_THAT(error_of("build a pyramid with red and blue at the base and red at the top"),
              HasSubstr("both at the base and at the top"));
  EXPECT_THAT(error_of("build a pyramid with red and blue at the base and green and orange on top"),
              HasSubstr("for the pyramid's top; it takes one"));
}

TEST(BadInstructions, ImpossibleColumns) {
  EXPECT_THAT(error_of("put the red cube on the red cube"), HasSubstr("on itself"));
  EXPECT_THAT(error_of("put the red cube on the blue cube and the red cube on the green cube"),
              HasSubstr("puts red_cube on both blue_cube and green_cube"));
  EXPECT_THAT(error_of("put the red cube on the blue cube and the blue cube on the red cube"),
              HasSubstr("circle"));
  EXPECT_THAT(error_of("stack red on blue and green on orange"),
              HasSubstr("as the base; a stack has one"));
  EXPECT_THAT(error_of("write an L with red or blue at the corner"),
              HasSubstr("for the L's corner"));
}

}  // namespace
}  // namespace narrate
