// Task Planner and Optimization Designer through the real HTTP client and a fake server:
// prompts carry the scene, rejected answers go back with their errors, retries are bounded.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

// Eigen before httplib.h: <resolv.h> (pulled in by httplib) defines a macro `_res` that
// breaks Eigen's headers when they come after it.
#include "common/two_cubes.hpp"
#include "fake_openai_server.hpp"
#include "narrate/core/error.hpp"
#include "narrate/language/designers.hpp"
#include "narrate/language/openai_backend.hpp"

namespace narrate::language {
namespace {

using testing::FakeOpenAiServer;
using ::testing::HasSubstr;
using testing::Reply;

struct LanguageBlocks : ::testing::Test {
  FakeOpenAiServer server;
  SceneState scene = testing::two_cubes();
  SceneFacts facts{&scene, {"open"}};
  std::unique_ptr<OpenAiBackend> backend;
  void SetUp() override {
    OpenAiConfig c;
    c.base_url = server.base_url();
    c.model = "fake";
    c.api_key_env = "";
    backend = std::make_unique<OpenAiBackend>(c);
  }
};

TEST_F(LanguageBlocks, TaskPlannerSendsTheSceneAndParsesTheAnswer) {
  server.script(
      {{200, "",
        "Sure:\n```json\n[\"open_gripper()\", \"move the gripper above the red cube\"]\n```"}});
  TaskPlanner tp(*backend, "SYSTEM TP");
  const Plan p = tp.plan("put the red cube on the blue one", facts, {""});
  ASSERT_EQ(p.tasks.size(), 2u);
  const auto seen = server.received();
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].body["messages"][0]["content"], "SYSTEM TP");
  const std::string user = seen[0].body["messages"][1]["content"];
  EXPECT_THAT(user, HasSubstr("red_cube: [0.420, 0.080, 0.020], size 0.040"));
  EXPECT_THAT(user, HasSubstr("Instruction: put the red cube on the blue one"));
}

TEST_F(LanguageBlocks, TaskPlannerRetriesWithTheErrorThenGivesUp) {
  server.script(
      {{200, "", "I would start by opening the gripper."}, {200, "", "[\"close_gripper()\"]"}});
  TaskPlanner tp(*backend, "SYSTEM TP");
  EXPECT_EQ(tp.plan("grab it", facts, {""}).tasks.size(), 1u);
  const auto seen = server.received();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_THAT(seen[1].body["messages"].back()["content"].get<std::string>(),
              HasSubstr("Your answer was rejected:\nplan: no JSON list"));
  server.script({{200, "", "no"}}, true);
  TaskPlanner stubborn(*backend, "SYSTEM TP", 3);
  try {
    stubborn.plan("grab it", facts, {""});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no usable plan in 3 attempts"));
  }
}

TEST_F(LanguageBlocks, OptimizationDesignerSendsRejectedMathBack) {
  server.script({{200, "", "{\"objective\": \"ca.norm_2(x - red_cub.position)**2\"}"},
                 {200, "",
                  "{\"objective\": \"ca.norm_2(x - red_cube.position)**2\", "
                  "\"inequality_constraints\": [\"0.06 - ca.norm_2(x - blue_cube.position)\"]}"}});
  OptimizationDesigner od(*backend, "SYSTEM OD");
  const Design d = od.design("move the gripper to the red cube avoiding the blue cube", facts);
  EXPECT_EQ(d.attempts, 2);
  ASSERT_EQ(d.rejected.size(), 1u);
  EXPECT_THAT(d.rejected[0], HasSubstr("did you mean `red_cube`?"));
  ASSERT_TRUE(d.formulation);
  EXPECT_EQ(d.formulation->scalar_inequalities(), 1u);
  const auto seen = server.received();
  EXPECT_THAT(seen[1].body["messages"].back()["content"].get<std::string>(),
              HasSubstr("unknown object `red_cub`"));
}

TEST_F(LanguageBlocks, GarbageMathAfterEveryAttemptIsACodeFailure) {
  server.script({{200, "", "{\"objective\": \"import os\"}"}}, true);
  OptimizationDesigner od(*backend, "SYSTEM OD", 2);
  try {
    od.design("move", facts);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no usable formulation in 2 attempts"));
    EXPECT_THAT(e.what(), HasSubstr("unexpected `import`"));
  }
  EXPECT_EQ(server.received().size(), 2u);
}

TEST_F(LanguageBlocks, FeedbackContinuesTheConversation) {
  server.script({{200, "", "{\"objective\": \"ca.sumsqr(x - red_cube.position)\"}"},
                 {200, "", "{\"objective\": \"ca.sumsqr(x - blue_cube.position)\"}"}});
  OptimizationDesigner od(*backend, "SYSTEM OD");
  od.design("move to the red cube", facts);
  const Design d = od.redesign("no, to the blue one", facts);
  EXPECT_EQ(d.answer.objective, "ca.sumsqr(x - blue_cube.position)");
  const auto msgs = server.received().at(1).body["messages"];
  ASSERT_EQ(msgs.size(), 4u);
  EXPECT_EQ(msgs[2]["role"], "assistant");
  EXPECT_THAT(msgs[3]["content"].get<std::string>(), HasSubstr("Feedback: no, to the blue one"));
}

}  // namespace
}  // namespace narrate::language
