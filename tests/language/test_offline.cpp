// The offline backend (rules, not an LLM) behind the real Task Planner and Optimization
// Designer: it reads the same requests a model would, its plans parse, its formulations compile
// against the scene, and what it does not understand is said clearly.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "narrate/core/error.hpp"
#include "narrate/dialect/formulation.hpp"
#include "narrate/language/designers.hpp"
#include "narrate/language/offline_backend.hpp"
#include "narrate/prompts/prompts.hpp"
#include "offline/rules.hpp"

namespace narrate::language {
namespace {

using ::testing::HasSubstr;

SceneState four_cubes() {
  SceneState s;
  ArmState a;
  a.position = {0.35, 0.0, 0.35};
  a.x0 = a.position;
  s.arms.push_back(a);
  const char* names[] = {"blue_cube", "red_cube", "green_cube", "orange_cube"};
  for (int i = 0; i < 4; ++i) {
    ObjectState o;
    o.name = names[i];
    o.position = {0.45 + 0.08 * (i % 2), -0.12 + 0.08 * i, 0.02};
    o.size = 0.04;
    o.psi = 0.1 * i;
    s.objects.push_back(o);
  }
  return s;
}

// Two arms ("left" on +y, "right" on -y) with their grippers at `position` mirrored in y.
SceneState two_arms(Vec3 position = {0.4, 0.3, 0.3}) {
  SceneState s;
  for (const char* n : {"left", "right"}) {
    ArmState a;
    a.name = n;
    a.position = {position.x(), n[0] == 'l' ? position.y() : -position.y(), position.z()};
    a.x0 = a.position;
    s.arms.push_back(a);
  }
  return s;
}

ObjectState object(const char* name, Vec3 position, double size, double psi = 0.0) {
  ObjectState o;
  o.name = name;
  o.position = position;
  o.size = size;
  o.psi = psi;
  return o;
}

struct Offline : ::testing::Test {
  OfflineBackend backend;
  SceneState scene = four_cubes();
  SceneFacts facts{&scene, {"open"}};

  std::vector<std::string> texts(const Plan& p) {
    std::vector<std::string> out;
    for (const auto& t : p.tasks) out.push_back(t.text);
    return out;
  }
  Plan plan(const std::string& instruction) {
    TaskPlanner tp(backend, std::string(prompts::get("task_planner_one_arm")));
    return tp.plan(instruction, facts, {""});
  }
  // Every motion sub-task of the plan gets a formulation that compiles against the scene.
  void formulate_all(const Plan& p) {
    for (const auto& t : p.tasks) {
      if (t.gripper) continue;
      OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_one_arm")));
      const Design d = od.design(t.text, facts);
      EXPECT_EQ(d.attempts, 1) << t.text;
      EXPECT_FALSE(d.answer.objective.empty()) << t.text;
    }
  }
  static int count(const std::vector<std::string>& v, const std::string& what) {
    return static_cast<int>(std::count_if(v.begin(), v.end(), [&](const std::string& s) {
      return s.find(what) != std::string::npos;
    }));
  }
};

TEST_F(Offline, StacksOnTheNamedBaseCube) {
  const Plan p = plan("stack all cubes on top of the green one");
  const auto t = texts(p);
  EXPECT_EQ(count(t, "close_gripper()"), 3);
  EXPECT_EQ(count(t, "open_gripper()"), 4);
  // Every cube but the base is carried; the base never is.
  for (const char* c : {"blue cube", "red cube", "orange cube"}) EXPECT_GE(count(t, c), 1) << c;
  for (const auto& s : t)
    if (s.find("move the green cube") != std::string::npos) ADD_FAILURE() << s;
  formulate_all(p);
}

TEST_F(Offline, PutsOneCubeOnAnother) {
  const Plan p = plan("put the red cube on the blue cube");
  EXPECT_EQ(count(texts(p), "close_gripper()"), 1);
  formulate_all(p);
}

TEST_F(Offline, BuildsAPyramidAndKeepsTheNamedCube) {
  const Plan p = plan(
      "build a pyramid with red and blue cube at the base, keep the blue cube at its original "
      "position");
  const auto t = texts(p);
  EXPECT_EQ(count(t, "close_gripper()"), 2) << "red moves next to blue, then the top";
  for (const auto& s : t)
    if (s.find("move the blue cube") != std::string::npos) ADD_FAILURE() << s;
  formulate_all(p);
}

TEST_F(Offline, PlansThePapersRealWorldQueries) {
  // Fig. "Real World Examples" (b): the green cube stays, the blue one joins it, red on top.
  const Plan p = plan(
      "build a pyramid with the green and blue cubes at the base and red cube at the top. keep "
      "the green cube at its original position");
  const auto t = texts(p);
  EXPECT_EQ(count(t, "close_gripper()"), 2);
  EXPECT_EQ(count(t, "move the blue cube 8 cm above the table"), 1) << "blue joins green";
  EXPECT_EQ(count(t, "move the red cube 8 cm above the green cube and the blue cube"), 1);
  for (const auto& s : t)
    if (s.find("move the green cube") != std::string::npos) ADD_FAILURE() << s;
  formulate_all(p);
  // (a) names a yellow cube, which these scenes do not have: the cubes there are are named.
  try {
    plan("make a stack of cubes on top of the yellow cube");
    FAIL();
  } catch (const LlmError& e) {
    EXPECT_EQ(e.kind(), LlmError::Kind::NotUnderstood);
    EXPECT_THAT(e.what(), HasSubstr("there is no yellow cube in the scene; its cubes are blue, "
                                    "red, green and orange"));
  }
}

TEST_F(Offline, StacksAListOfCubesInTheOrderNamed) {
  const auto t = texts(plan("put the red, green and orange cubes on top of the blue cube"));
  EXPECT_EQ(count(t, "close_gripper()"), 3);
  const auto at = [&](const std::string& s) {
    return std::find(t.begin(), t.end(), s) - t.begin();
  };
  const auto red = at("move the red cube down until it rests on the blue cube avoiding the green "
                      "cube and the orange cube");
  const auto green = at("move the green cube down until it rests on the red cube avoiding the "
                        "orange cube");
  const auto orange = at("move the orange cube down until it rests on the green cube");
  EXPECT_LT(red, green);
  EXPECT_LT(green, orange);
  EXPECT_LT(orange, static_cast<long>(t.size()));
}

TEST_F(Offline, WritesTheLetterLWithTheNamedCorner) {
  const Plan p = plan("write the letter L flat on the table with the orange cube at the corner");
  const auto t = texts(p);
  EXPECT_EQ(count(t, "close_gripper()"), 3);
  for (const auto& s : t)
    if (s.find("move the orange cube") != std::string::npos) ADD_FAILURE() << s;
  formulate_all(p);
}

TEST_F(Offline, FormulationsAvoidTheOtherCubes) {
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_one_arm")));
  const Design d = od.design(
      "move the gripper 10 cm above the red cube avoiding the blue cube and the green cube", facts);
  EXPECT_THAT(d.answer.objective, HasSubstr("red_cube"));
  ASSERT_EQ(d.answer.inequality_constraints.size(), 2u);
  EXPECT_THAT(d.answer.inequality_constraints[0], HasSubstr("blue_cube"));
  EXPECT_THAT(d.answer.inequality_constraints[1], HasSubstr("green_cube"));
}

TEST_F(Offline, AnUnknownColourOrInstructionSaysWhatItUnderstands) {
  try {
    plan("stack all cubes on top of the purple one");
    FAIL();
  } catch (const LlmError& e) {
    EXPECT_EQ(e.kind(), LlmError::Kind::NotUnderstood);
    EXPECT_THAT(e.what(), HasSubstr("purple"));
    EXPECT_THAT(e.what(), HasSubstr("blue"));
  }
  try {
    plan("make me a sandwich");
    FAIL();
  } catch (const LlmError& e) {
    EXPECT_THAT(e.what(), HasSubstr("not an LLM"));
    EXPECT_THAT(e.what(), HasSubstr("--llm openai"));
  }
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_one_arm")));
  EXPECT_THROW(od.design("juggle the cubes", facts), LlmError);
}

TEST_F(Offline, FeedbackChangesTheFormulation) {
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_one_arm")));
  const Design d =
      od.design("move the gripper 10 cm above the red cube avoiding the blue cube", facts);
  ASSERT_EQ(d.answer.inequality_constraints.size(), 1u);
  // A motion to a target already runs at the speed limit: slower caps the speed, faster lifts it.
  const Design slower = od.redesign("go half as fast", facts);
  ASSERT_EQ(slower.answer.inequality_constraints.size(), 2u);
  EXPECT_EQ(slower.answer.inequality_constraints[1], "ca.norm_2(dx) - 0.1");
  const Design faster = od.redesign("now twice as fast", facts);
  EXPECT_EQ(faster.answer.inequality_constraints[1], "ca.norm_2(dx) - 0.2");
  const Design wider = od.redesign("keep more distance from the blue cube", facts);
  EXPECT_NE(wider.answer.inequality_constraints[0], faster.answer.inequality_constraints[0]);
  const Design higher = od.redesign("go higher", facts);
  EXPECT_THAT(higher.answer.objective, HasSubstr("0.15"));
  // Not understood: the designer gets no formulation back and says why.
  try {
    od.redesign("sing a song", facts);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("feedback"));
  }
}

TEST_F(Offline, FasterOnATimeVaryingMotionRunsItsClockFaster) {
  dialect::OdAnswer circle;
  circle.objective =
      "ca.norm_2(x - red_cube.position - 0.1 * np.array([ca.cos(t), ca.sin(t), 1]))**2";
  const dialect::OdAnswer fast = offline::apply_feedback(circle, "go twice as fast");
  EXPECT_THAT(fast.objective, HasSubstr("ca.cos((2 * t))"));
  EXPECT_TRUE(fast.inequality_constraints.empty());
  dialect::OdAnswer target;
  target.objective = "ca.norm_2(x - red_cube.position)**2";
  try {
    offline::apply_feedback(target, "go twice as fast");
    FAIL();
  } catch (const offline::NotUnderstood& e) {
    EXPECT_THAT(e.what(), HasSubstr("speed limit"));
  }
}

TEST_F(Offline, TheTaskPlannerReplansFromFeedback) {
  TaskPlanner tp(backend, std::string(prompts::get("task_planner_one_arm")));
  tp.plan("stack all cubes on top of the blue one", facts, {""});
  const Plan stop = tp.replan("stop", facts, {""}, 3);
  ASSERT_EQ(stop.tasks.size(), 1u);
  EXPECT_EQ(stop.tasks[0].text, "stay where you are");
  const Plan other = tp.replan("put the red cube on the orange cube", facts, {""}, 3);
  EXPECT_EQ(count(texts(other), "close_gripper()"), 1);
}

TEST_F(Offline, TwoArmSubTasksNameEachRobot) {
  SceneState two = two_arms();
  two.objects = {object("pan_handle_left", {0.45, 0.2, 0.06}, 0.03),
                 object("pan_handle_right", {0.45, -0.2, 0.06}, 0.03)};
  SceneFacts f{&two, {"holding pan_handle_left", "holding pan_handle_right"}};
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_two_arms")));
  const Design d = od.design(
      "left robot: lift the pan by 10 cm keeping the distance between the grippers. right robot: "
      "lift the "
      "pan by 10 cm keeping the distance between the grippers",
      f);
  EXPECT_THAT(d.answer.objective, HasSubstr("x_left"));
  EXPECT_THAT(d.answer.objective, HasSubstr("x_right"));
  EXPECT_FALSE(d.answer.equality_constraints.empty());
  EXPECT_THROW(od.design("lift the pan", f), LlmError);
}

TEST_F(Offline, TheSteakIsTakenWithTheWristFacingForward) {
  // The steak leaves the fingers 2.5 mm a side: the wrist must turn to it, and to the one of its
  // two yaws that the Panda's last joint reaches (after the pan the nearer one lay past the
  // limit and the fingers landed on the steak).
  SceneState two = two_arms({0.1, 0.3, 0.15});
  for (auto& a : two.arms) a.psi = 2.7;  // turned far round by the pan's handle
  two.objects = {object("steak", {0.06, -0.36, 0.011}, 0.12, 0.1)};
  SceneFacts f{&two, {"open", "open"}};
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_two_arms")));
  const std::string task =
      "left robot: do nothing. right robot: move the gripper 10 cm above the steak";
  EXPECT_THAT(od.design(task, f).answer.objective,
              HasSubstr("(1 - ca.cos(psi_right - steak.psi))"));
  two.objects[0].psi = 3.0;  // the same steak turned half round: the other yaw faces forward
  const std::string turned = od.design(task, f).answer.objective;
  EXPECT_THAT(turned, HasSubstr("ca.cos(psi_right - (steak.psi + -3.14"));
  // A cube keeps either pair of faces.
  two.objects[0].name = "red_cube";
  two.objects[0].size = 0.04;
  EXPECT_THAT(od.design("left robot: do nothing. right robot: move the gripper 10 cm above the "
                        "red cube",
                        f)
                  .answer.objective,
              HasSubstr("ca.sin(2 * (psi_right - red_cube.psi))"));
}

TEST_F(Offline, TheSpongeGoesIntoTheSinkOnlyWhenTheHandIsClearOfThePanRim) {
  // Going down into the sink next to the pan the hand above the sponge reaches below the rim:
  // the sponge keeps above the rim until the hand (21 cm across the fingers) is clear, not only
  // the sponge (7 runs in 50 brushed the rim).
  SceneState two = two_arms();
  two.objects = {object("pan", {0.17, 0.0, 0.09}, 0.24),
                 object("pan_handle", {0.17, -0.2, 0.13}, 0.03),
                 // Carried above the pan, over the sink, off the pan's centre across the
                 // sponge's width (the hand's long axis).
                 object("sponge", {0.17, 0.04, 0.175}, 0.09), object("sink", {0.2, 0.0, 0.0}, 0.3)};
  two.arms[0].position = two.arms[0].x0 = {0.17, 0.04, 0.175};  // the left hand holds the sponge
  two.arms[1].position = two.arms[1].x0 = {0.17, -0.2, 0.13};   // the right one the pan's handle
  SceneFacts f{&two, {"holding sponge", "holding pan_handle"}};
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_two_arms")));
  // The separation from the pan's centre beyond which the sponge may go down: the number the
  // rim clearance's fmax term subtracts last.
  const auto clearance = [&] {
    const Design d = od.design(
        "left robot: lower the sponge into the sink clear of the pan. right robot: move the pan "
        "away from the sponge",
        f);
    // The sponge's bound over the rim, and the pan never lower than it was: the bound loosens
    // as the pan goes down, and the solver traded the pan's height for the sponge's depth until
    // a finger hit the table.
    EXPECT_THAT(d.answer.inequality_constraints,
                ::testing::UnorderedElementsAre(HasSubstr("ca.fmax"),
                                                "x0_right[2] - 0.003 - x_right[2]"));
    std::string c;
    for (const auto& g : d.answer.inequality_constraints)
      if (g.find("ca.fmax") != std::string::npos) c = g;
    const auto close = c.rfind(')');
    const auto minus = c.rfind(" - ", close);
    EXPECT_NE(minus, std::string::npos) << c;
    return std::make_pair(std::stod(c.substr(minus + 3, close - minus - 3)), c);
  };
  const auto [clear_from_centre, c] = clearance();
  EXPECT_GT(clear_from_centre, 0.12 + 0.1) << c;  // the pan's radius and the hand's half-length
  // Carried a little lower than planned: it keeps that height until clear, instead of the bound
  // starting at its position (it went down at once and the hand hit the rim).
  two.objects[2].position.z() = two.arms[0].position.z() = two.arms[0].x0.z() = 0.15;
  const auto [lower_clear, lower] = clearance();
  EXPECT_GT(lower_clear, 0.12 + 0.1) << lower;
}

}  // namespace
}  // namespace narrate::language
