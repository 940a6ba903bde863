// parse_query: the judges' reading of a task's query (the stack's base, the pyramid's base, the
// objects to keep in place).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "narrate/core/error.hpp"
#include "narrate/sim/task_query.hpp"

namespace narrate::sim {
namespace {

using ::testing::HasSubstr;

TEST(Query, ReadsBasesAndKeeps) {
  EXPECT_EQ(parse_query(make_scene(Task::Stack, 1), default_query(Task::Stack)).stack_base,
            "blue_cube");
  EXPECT_EQ(
      parse_query(make_scene(Task::Stack, 1), "Stack everything on the GREEN cube").stack_base,
      "green_cube");
  EXPECT_EQ(parse_query(make_scene(Task::Stack, 1), "put the red cube on top of the orange one")
                .stack_base,
            "orange_cube");
  const TaskQuery p = parse_query(make_scene(Task::Pyramid, 1), default_query(Task::Pyramid));
  EXPECT_THAT(p.pyramid_base, ::testing::UnorderedElementsAre("red_cube", "blue_cube"));
  EXPECT_TRUE(p.keep.empty());
  const TaskQuery k =
      parse_query(make_scene(Task::Pyramid, 1),
                  "build a pyramid with green and orange at the base, keep the orange cube at "
                  "its original position");
  EXPECT_THAT(k.pyramid_base, ::testing::UnorderedElementsAre("green_cube", "orange_cube"));
  EXPECT_THAT(k.keep, ::testing::ElementsAre("orange_cube"));
  EXPECT_TRUE(parse_query(make_scene(Task::L, 1), default_query(Task::L)).keep.empty());
  EXPECT_THAT(
      parse_query(make_scene(Task::Clean, 1), "clean the pan, keep the sponge's box where it is")
          .keep,
      ::testing::ElementsAre("sponge"));
}

// The paper's queries, exactly as it prints them (its real-world figure's too).
TEST(Query, ReadsThePapersQueries) {
  for (Task t : {Task::Stack, Task::Pyramid, Task::L, Task::Clean, Task::MoveWet, Task::CookSteak})
    EXPECT_NO_THROW(parse_query(make_scene(t, 1), default_query(t))) << task_name(t);
  const TaskQuery real = parse_query(make_scene(Task::Pyramid, 1),
                                     "build a pyramid with the green and blue cubes at the base "
                                     "and red cube at the top. keep the green cube at its "
                                     "original position");
  EXPECT_THAT(real.pyramid_base, ::testing::UnorderedElementsAre("green_cube", "blue_cube"));
  EXPECT_EQ(real.pyramid_top, "red_cube");
  EXPECT_THAT(real.keep, ::testing::ElementsAre("green_cube"));
  // Its other real-world query names a cube our scenes do not have: the message lists theirs.
  try {
    parse_query(make_scene(Task::Stack, 1), "make a stack of cubes on top of the yellow cube");
    ADD_FAILURE() << "a yellow base was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no yellow cube"));
    EXPECT_THAT(e.what(), HasSubstr("blue, red, green and orange"));
  }
  EXPECT_EQ(parse_query(make_scene(Task::Stack, 1),
                        "put the red, green and orange cubes on top of the blue cube")
                .stack_base,
            "blue_cube");
}

TEST(Query, AQueryOfAnotherTaskIsBadInput) {
  EXPECT_THROW(parse_query(make_scene(Task::Pyramid, 1), "stack all cubes on the blue one"),
               InputError);
  // The kitchen tasks' criteria are fixed: an unread query leaves them as they are.
  EXPECT_TRUE(parse_query(make_scene(Task::Clean, 1), "scrub scrub scrub").keep.empty());
}

TEST(Query, UndecidedBasesAreBadInput) {
  EXPECT_THROW(parse_query(make_scene(Task::Stack, 1), "stack all cubes"), InputError);
  EXPECT_THROW(
      parse_query(make_scene(Task::Pyramid, 1), "build a pyramid with the red cube at the base"),
      InputError);
  EXPECT_THROW(parse_query(make_scene(Task::Pyramid, 1), "build a pyramid of red, green and blue"),
               InputError);
}

}  // namespace
}  // namespace narrate::sim
