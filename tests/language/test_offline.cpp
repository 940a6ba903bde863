// The offline backend (rules, not an LLM) behind the real Task Planner and Optimization
// Designer: it reads the same requests a model would, its plans parse, its formulations compile
// against the scene, and what it does not understand is said clearly.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "narrate/core/error.hpp"
#include "narrate/dialect/formulation.hpp"
#include "narrate/language/designers.hpp"
#include "narrate/language/offline_backend.hpp"
#include "narrate/prompts/prompts.hpp"
#include "narrate/symbolic/graph.hpp"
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

// A formulation's values at the scene's current state: decision variables at the arms' state.
struct Values {
  double objective = 0.0;
  std::vector<double> inequalities, equalities;
};

Values evaluate(const dialect::Formulation& f, const SceneState& at) {
  std::vector<double> in(f.layout.size());
  f.layout.fill(at, in);
  Values v;
  v.objective = f.graph->evaluate(f.objective, in);
  for (const auto& c : f.inequalities)
    for (auto e : c.elements) v.inequalities.push_back(f.graph->evaluate(e, in));
  for (const auto& c : f.equalities)
    for (auto e : c.elements) v.equalities.push_back(f.graph->evaluate(e, in));
  return v;
}

// A design's formulation as the designer compiled it (it compiles every answer it accepts).
Values evaluate(const std::optional<dialect::Formulation>& f, const SceneState& at) {
  if (!f) throw std::runtime_error("the design carries no compiled formulation");
  return evaluate(*f, at);
}

double largest(const std::vector<double>& v) {
  return v.empty() ? -1e9 : *std::max_element(v.begin(), v.end());
}

// The kitchen things with the geometry the simulator tells of them (m, in the object's frame).
ObjectState pan(Vec3 position, double psi = 0.0) {
  ObjectState o = object("pan", position, 0.24, psi);
  o.geometry.box = {Vec3(0, 0, 0.0255), Vec3(0.12, 0.12, 0.0255)};
  o.geometry.rim_height = 0.051;
  o.geometry.floor_height = 0.006;
  o.geometry.inner_radius = 0.114;
  o.geometry.outer_radius = 0.12;
  return o;
}

ObjectState sponge(Vec3 position, double psi = 0.0) {
  ObjectState o = object("sponge", position, 0.09, psi);
  o.geometry.box = {Vec3::Zero(), Vec3(0.045, 0.03, 0.017)};
  return o;
}

ObjectState sink(Vec3 position) {
  ObjectState o = object("sink", position, 0.3);
  o.geometry.box = {Vec3(0, 0, -0.08), Vec3(0.15, 0.15, 0.08)};
  o.geometry.basin = {Vec3(0, 0, -0.075), Vec3(0.14, 0.14, 0.075)};
  return o;
}

ObjectState steak(Vec3 position, double psi = 0.0) {
  ObjectState o = object("steak", position, 0.12, psi);
  o.geometry.box = {Vec3::Zero(), Vec3(0.06, 0.0375, 0.011)};
  return o;
}

// The Move Wet scene as the simulator lays it out (sponge on +y, the pan with its one handle on
// -y, the sink between them), both grippers at their home positions and open.
SceneState wet_scene() {
  SceneState s = two_arms({-0.093, 0.3, 0.487});
  s.objects = {sink({0.2, 0.0, 0.0}), object("sink_basin", {0.2, 0.0, -0.15}, 0.3),
               sponge({-0.05, 0.32, 0.0175}), pan({-0.04, -0.33, 0.0}, M_PI / 2),
               object("pan_handle", {-0.04, -0.528, 0.03}, 0.022, -M_PI / 2)};
  return s;
}

ObjectState& find(SceneState& s, const std::string& name) {
  for (auto& o : s.objects)
    if (o.name == name) return o;
  throw std::runtime_error("no " + name);
}

// Moves an arm's gripper (and its x0, as at the start of a sub-task) by d; with `held`, the
// object it holds too.
void carry(SceneState& s, const std::string& arm, const Vec3& d,
           const std::vector<std::string>& held = {}) {
  ArmState* a = s.arm(arm);
  a->position += d;
  a->x0 = a->position;
  for (const auto& h : held) find(s, h).position += d;
}

struct Offline : ::testing::Test {
  OfflineBackend backend;
  SceneState scene = four_cubes();
  SceneFacts facts{&scene, {"open"}, MotionLimits{0.2, 1.0}};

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
  EXPECT_EQ(count(t, "put the blue cube on the table"), 1) << "blue joins green";
  EXPECT_EQ(count(t, "put the red cube on the green cube and the blue cube"), 1);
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
  const auto red =
      at("put the red cube on the blue cube avoiding the green cube and the orange "
         "cube");
  const auto green = at("put the green cube on the red cube avoiding the orange cube");
  const auto orange = at("put the orange cube on the green cube");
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
  const MotionLimits limits{0.2, 1.0};
  const dialect::OdAnswer fast = offline::apply_feedback(circle, "go twice as fast", limits);
  EXPECT_THAT(fast.objective, HasSubstr("ca.cos((2 * t))"));
  EXPECT_TRUE(fast.inequality_constraints.empty());
  dialect::OdAnswer target;
  target.objective = "ca.norm_2(x - red_cube.position)**2";
  try {
    offline::apply_feedback(target, "go twice as fast", limits);
    FAIL();
  } catch (const offline::NotUnderstood& e) {
    EXPECT_THAT(e.what(), HasSubstr("speed limit (0.2 m/s per axis)"));
  }
  // Slower caps the speed at a fraction of the limit the scene tells; with none told it says so.
  const dialect::OdAnswer slow = offline::apply_feedback(target, "go half as fast", {0.3, 1.0});
  EXPECT_THAT(slow.inequality_constraints, ::testing::ElementsAre("ca.norm_2(dx) - 0.15"));
  try {
    offline::apply_feedback(target, "go half as fast", {});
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
  two.objects = {steak({0.06, -0.36, 0.011}, 0.1)};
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

TEST_F(Offline, GoesStraightToTheGraspAndThePlace) {
  // No stop 10 cm above every cube: the gripper goes to the grasp, the cube to its place, and
  // the formulations' constraints keep clear of the other cubes on the way.
  const Plan p = plan("stack all cubes on top of the blue one");
  const auto t = texts(p);
  EXPECT_EQ(count(t, " above "), 0);
  EXPECT_EQ(count(t, "move the gripper to the "), 3);
  // Each cube straight up off the table first, by less than the 10 cm of before.
  EXPECT_EQ(count(t, " by 5 cm"), 3);
  EXPECT_EQ(count(t, "put the "), 3);
  // Up out of a released cube before the next grasp, and the plan ends with the last release.
  EXPECT_EQ(count(t, "move the gripper 6 cm up"), 2);
  EXPECT_EQ(t.back(), "open_gripper()");
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_one_arm")));
  const Design d = od.design(t[1], facts);
  EXPECT_EQ(d.answer.inequality_constraints.size(), 3u) << "spheres around the other cubes";
  // The grasp comes down from above: beside the cube at its height costs more than 5 cm over it.
  const std::string lead = "move the gripper to the ";
  ASSERT_EQ(t[1].rfind(lead, 0), 0u) << t[1];
  const std::string colour = t[1].substr(lead.size(), t[1].find(' ', lead.size()) - lead.size());
  const ObjectState* cube = scene.object(colour + "_cube");
  ASSERT_NE(cube, nullptr) << t[1];
  SceneState beside = scene, over = scene;
  beside.arms[0].position = cube->position + Vec3(0.0, 0.03, 0.0);
  over.arms[0].position = cube->position + Vec3(0.0, 0.03, 0.05);
  EXPECT_LT(evaluate(d.formulation, over).objective, evaluate(d.formulation, beside).objective);
  formulate_all(p);
}

TEST_F(Offline, LeavesAStackItBuiltWithoutClimbingOverIt) {
  // Just after a release over a stack the gripper travels over the spheres of the cubes still on
  // the table, not over the stack's (it starts above that and leaves it downhill).
  scene.objects[1].position = scene.objects[0].position + Vec3(0.0, 0.0, 0.04);  // red on blue
  // Where the 6 cm lift after the release leaves the gripper.
  scene.arms[0].position = scene.arms[0].x0 = scene.objects[1].position + Vec3(0.0, 0.0, 0.06);
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_one_arm")));
  const Design d = od.design(
      "move the gripper to the green cube avoiding the blue cube, the red cube and the orange cube",
      facts);
  // 2 cm over the orange cube's sphere (1.5 edges), from the green cube's centre; over red's it
  // would be 0.12.
  EXPECT_THAT(d.answer.objective, HasSubstr("0.08 * ca.sumsqr"));
  EXPECT_EQ(d.answer.inequality_constraints.size(), 3u) << "the stack is still avoided";
  EXPECT_LE(largest(evaluate(d.formulation, scene).inequalities), 1e-9);
}

TEST_F(Offline, AHeldCubeComesOntoAStackFromAbove) {
  // Onto a cube the held cube may not come in from the side at the support's height: it swept
  // the top cube off a stack. The bound holds where the sub-task starts.
  scene.arms[0].position = scene.arms[0].x0 = scene.objects[1].position;  // holding red
  SceneFacts holding{&scene, {"holding red_cube"}};
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_one_arm")));
  const Design d = od.design("put the red cube on the blue cube avoiding the green cube", holding);
  ASSERT_EQ(d.answer.inequality_constraints.size(), 2u);
  const auto onto =
      std::find_if(d.answer.inequality_constraints.begin(), d.answer.inequality_constraints.end(),
                   [](const std::string& g) { return g.find("ca.fmax") != std::string::npos; });
  ASSERT_NE(onto, d.answer.inequality_constraints.end());
  const auto at = static_cast<std::size_t>(onto - d.answer.inequality_constraints.begin());
  EXPECT_LE(largest(evaluate(d.formulation, scene).inequalities), 0.0);
  SceneState side = scene;
  side.arms[0].position = scene.objects[0].position + Vec3(0.03, 0.0, 0.0);  // beside blue
  EXPECT_GT(evaluate(d.formulation, side).inequalities[at], 0.0);
  SceneState on = scene;
  on.arms[0].position = scene.objects[0].position + Vec3(0.0, 0.0, 0.042);  // on top of it
  EXPECT_LE(largest(evaluate(d.formulation, on).inequalities), 0.0);
}

TEST_F(Offline, ACubeSetDownNextToAnotherComesDownBesideIt) {
  // Next to the blue cube the held cube rests 1.25 edges from it; the sphere around the blue
  // cube is 1.2 edges there, not the 1.5 that stopped the gripper short of the place, and within
  // an edge of the blue cube the held cube stays over its top (it had landed on its edge).
  scene.arms[0].position = scene.arms[0].x0 = scene.objects[1].position;
  SceneFacts holding{&scene, {"holding red_cube"}};
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_one_arm")));
  const Design d = od.design(
      "put the red cube on the table in front of the blue cube avoiding the blue cube and the "
      "green cube",
      holding);
  const auto& g = d.answer.inequality_constraints;
  ASSERT_EQ(g.size(), 3u) << ::testing::PrintToString(g);
  EXPECT_THAT(g, ::testing::Contains("1.2 * blue_cube.size - ca.norm_2(x - blue_cube.position)"));
  EXPECT_THAT(g, ::testing::Contains("1.5 * green_cube.size - ca.norm_2(x - green_cube.position)"));
  EXPECT_LE(largest(evaluate(d.formulation, scene).inequalities), 0.0) << "where it starts";
  SceneState placed = scene;
  placed.arms[0].position = scene.objects[0].position + Vec3(1.25 * 0.04, 0.0, 0.002);
  EXPECT_LE(largest(evaluate(d.formulation, placed).inequalities), 0.0) << "at the place";
  // Over the blue cube's edge with its underside level with the blue cube's top: outside the
  // sphere, but out.
  SceneState on_edge = scene;
  on_edge.arms[0].position = scene.objects[0].position + Vec3(0.035, 0.0, 0.04);
  const Values v = evaluate(d.formulation, on_edge);
  EXPECT_GT(largest(v.inequalities), 0.0);
  EXPECT_EQ(
      std::count_if(v.inequalities.begin(), v.inequalities.end(), [](double x) { return x > 0.0; }),
      1);
}

TEST_F(Offline, MovesTheWetSpongeAsThePaperDoes) {
  SceneState wet = wet_scene();
  SceneFacts f{&wet, {"open", "open"}};
  TaskPlanner tp(backend, std::string(prompts::get("task_planner_two_arms")));
  const std::string query =
      "move the sponge to the sink with the left robot but since it's wet make sure not to drop "
      "water using the pan";
  const auto t = texts(tp.plan(query, f, {"left", "right"}));
  // Lift the sponge straight up (its place is exempt from the drip rule), bring the pan beneath
  // it with the other arm, carry both to the sink, the pan backs out, the sponge is let go.
  const auto at = [&](const std::string& what) {
    return std::find_if(t.begin(), t.end(),
                        [&](const std::string& s) { return s.find(what) != std::string::npos; }) -
           t.begin();
  };
  const auto lift = at("left robot: lift the sponge by"), under = at("move the pan under"),
             carry = at("left robot: carry the sponge over the sink"),
             away = at("move the pan away from the sponge");
  ASSERT_LT(away, static_cast<long>(t.size())) << ::testing::PrintToString(t);
  EXPECT_LT(lift, under);
  EXPECT_LT(under, carry);
  EXPECT_LT(carry, away);
  EXPECT_THAT(t[lift], HasSubstr("right robot: lift the pan"));
  EXPECT_THAT(t[under], HasSubstr("left robot: do nothing"));
  EXPECT_THAT(t[carry], HasSubstr("right robot: keep the pan under the sponge"));
  EXPECT_EQ(t.back(), "left robot: open_gripper(). right robot: do nothing");
  // With the right robot named, the arms swap.
  TaskPlanner tp2(backend, std::string(prompts::get("task_planner_two_arms")));
  const auto swapped = texts(tp2.plan(
      "move the sponge to the sink with the right robot but since it's wet make sure not to drop "
      "water using the pan",
      f, {"left", "right"}));
  EXPECT_EQ(swapped.back(), "left robot: do nothing. right robot: open_gripper()");
  // Without a sink there is nowhere to take it.
  wet.objects.erase(wet.objects.begin(), wet.objects.begin() + 2);
  TaskPlanner tp3(backend, std::string(prompts::get("task_planner_two_arms")));
  try {
    tp3.plan(query, f, {"left", "right"});
    FAIL();
  } catch (const LlmError& e) {
    EXPECT_THAT(e.what(), HasSubstr("sink"));
  }
}

TEST_F(Offline, TheWetSpongeFormulationsHoldWhereTheirSubTasksStart) {
  // Each motion of the plan, in the scene as it is when that sub-task starts: the formulation
  // compiles, its constraints hold there (an infeasible start is an OD failure), and the ones
  // that guard the sponge and the pan bite where they should.
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_two_arms")));
  SceneState s = wet_scene();
  const auto design = [&](const std::string& task, std::vector<std::string> grippers) {
    SceneFacts f{&s, std::move(grippers)};
    const Design d = od.design(task, f);
    EXPECT_EQ(d.attempts, 1) << task;
    const Values v = evaluate(d.formulation, s);
    EXPECT_LE(largest(v.inequalities), 1e-9) << task;
    for (double e : v.equalities) EXPECT_NEAR(e, 0.0, 1e-9) << task;
    return d;
  };
  // The pan's handle is taken with the wrist turned towards the sponge: with the other yaw the
  // wrist reached its limit on the way and the pan swung off.
  const Design grasp = design(
      "left robot: move the gripper to the sponge. right robot: move the gripper to the pan handle",
      {"open", "open"});
  EXPECT_THAT(grasp.answer.objective, HasSubstr("ca.cos(psi_right - (pan_handle.psi + 3.14159"));
  // Grasped, then lifted: the sponge 12 cm, the pan 4 cm.
  s.arms[0].position = s.arms[0].x0 = find(s, "sponge").position;
  s.arms[1].position = s.arms[1].x0 = find(s, "pan_handle").position;
  s.arms[1].psi = M_PI / 2;
  const std::vector<std::string> holding = {"holding sponge", "holding pan_handle"};
  design("left robot: lift the sponge by 12 cm. right robot: lift the pan by 4 cm", holding);
  carry(s, "left", {0, 0, 0.12}, {"sponge"});
  carry(s, "right", {0, 0, 0.04}, {"pan", "pan_handle"});
  const Design under =
      design("left robot: do nothing. right robot: move the pan under the sponge", holding);
  // The pan beneath the sponge with its rim level with the sponge's underside breaks the rim
  // bound; 1 cm lower it holds.
  const Vec3 to_sponge(find(s, "sponge").position.x() - find(s, "pan").position.x(),
                       find(s, "sponge").position.y() - find(s, "pan").position.y() - 0.07, 0.0);
  const double rim_at_underside =
      find(s, "sponge").position.z() - 0.017 - 0.051 - find(s, "pan").position.z();
  SceneState level = s, lower = s;
  carry(level, "right", to_sponge + Vec3(0, 0, rim_at_underside), {"pan", "pan_handle"});
  EXPECT_GT(largest(evaluate(under.formulation, level).inequalities), 0.0);
  carry(lower, "right", to_sponge + Vec3(0, 0, rim_at_underside - 0.01), {"pan", "pan_handle"});
  EXPECT_LE(largest(evaluate(under.formulation, lower).inequalities), 0.0);
  // Beneath it: both go to the sink with the pan's offset to the sponge fixed.
  carry(s, "right", to_sponge, {"pan", "pan_handle"});
  const Design together = design(
      "left robot: carry the sponge over the sink. right robot: keep the pan under the sponge",
      holding);
  EXPECT_EQ(together.answer.equality_constraints.size(), 2u);
  // The sponge's goal is over the sink's opening, inside its walls.
  SceneState over_sink = s;
  over_sink.arms[0].position = {0.11, 0.09, s.arms[0].position.z()};
  EXPECT_LT(evaluate(together.formulation, over_sink).objective, 1e-3);
  EXPECT_GT(evaluate(together.formulation, s).objective, 0.05);
  const Vec3 to_sink = over_sink.arms[0].position - s.arms[0].position;
  carry(s, "left", to_sink, {"sponge"});
  carry(s, "right", to_sink, {"pan", "pan_handle"});
  const Design away =
      design("left robot: do nothing. right robot: move the pan away from the sponge", holding);
  EXPECT_THAT(away.answer.inequality_constraints,
              ::testing::ElementsAre("x0_right[2] - 0.003 - x_right[2]"));
  // In a one-arm scene these sentences are not understood.
  SceneState one = four_cubes();
  SceneFacts f1{&one, {"open"}};
  OptimizationDesigner od1(backend, std::string(prompts::get("optimization_designer_one_arm")));
  EXPECT_THROW(od1.design("move the pan under the sponge", f1), LlmError);
}

TEST_F(Offline, TheSpongeComesIntoThePanOverItsRim) {
  // Cleaning: straight from its place into the pan, its underside over the rim until it is over
  // the pan's base (5.1 cm high).
  SceneState s = scene;
  s.objects = {pan({0.12, -0.06, 0.0}), sponge({-0.02, 0.22, 0.0175})};
  s.arms[0].position = s.arms[0].x0 = s.objects[1].position;
  SceneFacts f{&s, {"holding sponge"}};
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_one_arm")));
  const Design d = od.design("put the sponge in the pan", f);
  // Over the rim, higher is cheaper than at the rim's height.
  SceneState at_rim = s, above_rim = s;
  at_rim.arms[0].position = {0.12, -0.06 + 0.14, 0.045};
  above_rim.arms[0].position = {0.12, -0.06 + 0.14, 0.09};
  EXPECT_LT(evaluate(d.formulation, above_rim).objective,
            evaluate(d.formulation, at_rim).objective);
  SceneFacts open{&s, {"open"}};
  TaskPlanner tp(backend, std::string(prompts::get("task_planner_one_arm")));
  const auto t = texts(tp.plan("clean the pan with the sponge", open, {""}));
  EXPECT_EQ(count(t, " above "), 0);
  EXPECT_EQ(count(t, "put the sponge in the pan"), 1);
}

TEST_F(Offline, CooksTheSteakWithBothHandsOutOfTheHandlesFirst) {
  SceneState s = two_arms({-0.1, 0.3, 0.49});
  ObjectState burner = object("stove_burner", {0.25, 0.0, 0.035}, 0.18);
  burner.geometry.outer_radius = 0.09;
  s.objects = {pan({-0.05, 0.0, 0.0}), object("pan_handle_left", {-0.05, 0.198, 0.03}, 0.022),
               object("pan_handle_right", {-0.05, -0.198, 0.03}, 0.022), steak({0.1, -0.35, 0.011}),
               burner};
  SceneFacts f{&s, {"open", "open"}};
  TaskPlanner tp(backend, std::string(prompts::get("task_planner_two_arms")));
  const Plan p = tp.plan("cook the steak", f, {"left", "right"});
  const auto t = texts(p);
  const auto up = std::find(t.begin(), t.end(),
                            "left robot: move the gripper 6 cm up. right robot: move the gripper 6 "
                            "cm up");
  ASSERT_NE(up, t.end()) << ::testing::PrintToString(t);
  EXPECT_EQ(*(up - 1), "left robot: open_gripper(). right robot: open_gripper()");
  // The steak lies on the right arm's side: that arm fetches it, the other waits.
  EXPECT_EQ(*(up + 1),
            "left robot: do nothing. right robot: move the gripper 10 cm above the steak");
  EXPECT_EQ(t.back(), "left robot: do nothing. right robot: open_gripper()");
  // Every motion compiles against the scene as it is at the start.
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_two_arms")));
  EXPECT_EQ(od.design(t[1], f).attempts, 1);
}

TEST_F(Offline, KitchenMotionsReadTheirGeometryFromTheDescription) {
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_one_arm")));
  SceneState s = scene;
  s.objects = {pan({0.12, -0.06, 0.0}), sponge({-0.02, 0.22, 0.0175})};
  s.arms[0].position = s.arms[0].x0 = s.objects[1].position;
  SceneFacts f{&s, {"holding sponge"}};
  // A taller rim: the sponge comes in higher over it.
  const std::string low = od.design("put the sponge in the pan", f).answer.objective;
  s.objects[0].geometry.rim_height = 0.08;
  const std::string high = od.design("put the sponge in the pan", f).answer.objective;
  EXPECT_NE(low, high);
  // Its underside 1 cm over the 8 cm rim until it is over the pan: it travels 8 cm over the
  // height where its underside is 1 cm off the pan's floor.
  EXPECT_THAT(high, HasSubstr("np.array([0, 0, 0.08 * ca.sumsqr"));
  // A sponge whose size the description does not tell: the rule says what it lacks.
  s.objects[1].geometry = {};
  try {
    od.design("put the sponge in the pan", f);
    FAIL();
  } catch (const LlmError& e) {
    EXPECT_THAT(e.what(), HasSubstr("tells no half extents of the sponge"));
  }
}

TEST_F(Offline, TheWetSpongeRulesSayWhichGeometryIsMissing) {
  OptimizationDesigner od(backend, std::string(prompts::get("optimization_designer_two_arms")));
  SceneState s = wet_scene();
  s.arms[0].position = s.arms[0].x0 = find(s, "sponge").position + Vec3(0, 0, 0.12);
  find(s, "sponge").position.z() += 0.12;
  s.arms[1].position = s.arms[1].x0 = find(s, "pan_handle").position;
  const SceneFacts f{&s, {"holding sponge", "holding pan_handle"}};
  const auto error = [&](const std::string& task) -> std::string {
    try {
      od.design(task, f);
    } catch (const LlmError& e) {
      return e.what();
    }
    return "";
  };
  const std::string under = "left robot: do nothing. right robot: move the pan under the sponge";
  const std::string sink_task =
      "left robot: carry the sponge over the sink. right robot: keep the pan under the sponge";
  EXPECT_EQ(error(under), "");
  EXPECT_EQ(error(sink_task), "");
  find(s, "pan").geometry.rim_height = 0.0;
  EXPECT_THAT(error(under), HasSubstr("tells no rim height of the pan"));
  find(s, "pan").geometry.inner_radius = 0.0;
  EXPECT_THAT(error(under), HasSubstr("tells no inner radius of the pan"));
  find(s, "sink").geometry.basin = {};
  EXPECT_THAT(error(sink_task), HasSubstr("tells no basin of the sink"));
}

}  // namespace
}  // namespace narrate::language
