// The embedded prompts exist, and the example answers they teach are valid in this project's
// own parsers: a prompt can never teach a form the dialect rejects.

#include <gtest/gtest.h>

#include "narrate/dialect/formulation.hpp"
#include "narrate/language/plan.hpp"
#include "narrate/prompts/prompts.hpp"

namespace narrate {
namespace {

std::string example_answer(std::string_view prompt) {
  const auto at = prompt.rfind("Answer:\n");
  EXPECT_NE(at, std::string_view::npos);
  return std::string(prompt.substr(at + 8));
}

TEST(Prompts, AllFourAreEmbedded) {
  EXPECT_EQ(prompts::names().size(), 4u);
  EXPECT_THROW(prompts::get("no_such_prompt"), std::out_of_range);
  for (auto name : prompts::names()) EXPECT_GT(prompts::get(name).size(), 500u) << name;
}

TEST(Prompts, TaskPlannerExamplesParse) {
  EXPECT_GE(language::parse_plan(example_answer(prompts::get("task_planner_one_arm")), {""}).tasks.size(), 5u);
  EXPECT_GE(language::parse_plan(example_answer(prompts::get("task_planner_two_arms")), {"left", "right"})
                .tasks.size(),
            5u);
}

TEST(Prompts, OptimizationDesignerExamplesCompile) {
  for (const char* name : {"optimization_designer_one_arm", "optimization_designer_two_arms"}) {
    SCOPED_TRACE(name);
    dialect::Environment env;
    env.infer_objects = true;
    const auto answer = dialect::parse_od_answer(example_answer(prompts::get(name)));
    EXPECT_NO_THROW(dialect::compile(answer, env));
  }
}

}  // namespace
}  // namespace narrate
