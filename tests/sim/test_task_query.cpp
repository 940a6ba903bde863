// parse_query: the judges' reading of a task's query (the stack's base, the pyramid's base, the
// objects to keep in place).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "narrate/core/error.hpp"
#include "narrate/sim/task_query.hpp"

namespace narrate::sim {
namespace {

TEST(Query, ReadsBasesAndKeeps) {
  EXPECT_EQ(parse_query(Task::Stack, default_query(Task::Stack)).stack_base, "blue_cube");
  EXPECT_EQ(parse_query(Task::Stack, "Stack everything on the GREEN cube").stack_base,
            "green_cube");
  EXPECT_EQ(parse_query(Task::Stack, "put the red cube on top of the orange one").stack_base,
            "orange_cube");
  const TaskQuery p = parse_query(Task::Pyramid, default_query(Task::Pyramid));
  EXPECT_THAT(p.pyramid_base, ::testing::UnorderedElementsAre("red_cube", "blue_cube"));
  EXPECT_TRUE(p.keep.empty());
  const TaskQuery k =
      parse_query(Task::Pyramid,
                  "build a pyramid with green and orange at the base, keep the orange cube at "
                  "its original position");
  EXPECT_THAT(k.pyramid_base, ::testing::UnorderedElementsAre("green_cube", "orange_cube"));
  EXPECT_THAT(k.keep, ::testing::ElementsAre("orange_cube"));
  EXPECT_TRUE(parse_query(Task::L, default_query(Task::L)).keep.empty());
  EXPECT_THAT(parse_query(Task::Clean, "clean the pan, keep the sponge's box where it is").keep,
              ::testing::ElementsAre("sponge"));
}

TEST(Query, UndecidedBasesAreBadInput) {
  EXPECT_THROW(parse_query(Task::Stack, "stack all cubes"), InputError);
  EXPECT_THROW(parse_query(Task::Pyramid, "build a pyramid with the red cube at the base"),
               InputError);
  EXPECT_THROW(parse_query(Task::Pyramid, "build a pyramid of red, green and blue"), InputError);
}

}  // namespace
}  // namespace narrate::sim
