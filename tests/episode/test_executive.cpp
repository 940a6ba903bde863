// The episode executive on its own: no simulator, no solver. Scenes and MPC outcomes are made up
// tick by tick, so every rule of the progression (eq. 8), the gripper steps, the retries and the
// Cd failure, feedback and re-planning is checked exactly.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>

#include "narrate/core/error.hpp"
#include "narrate/episode/executive.hpp"
#include "narrate/episode/stages.hpp"

namespace narrate::episode {
namespace {

using ::testing::HasSubstr;

dialect::OdAnswer answer(const std::string& objective, std::vector<std::string> ineq = {}) {
  dialect::OdAnswer a;
  a.objective = objective;
  a.inequality_constraints = std::move(ineq);
  return a;
}

Step motion(const std::string& text,
            const std::string& objective = "ca.norm_2(x - blue_cube.position)**2") {
  Step s;
  s.task.text = text;
  s.od = answer(objective);
  return s;
}

Step gripper(GripperAction action, const std::string& arm = "") {
  Step s;
  s.task.text = action == GripperAction::Close ? "close_gripper()" : "open_gripper()";
  s.task.gripper = true;
  s.task.actions[arm] = action;
  return s;
}

SceneState scene(double width = 0.08) {
  SceneState s;
  ArmState a;
  a.position = Vec3(0.4, 0.0, 0.3);
  a.x0 = a.position;
  a.gripper_width = width;
  s.arms.push_back(a);
  ObjectState cube;
  cube.name = "blue_cube";
  cube.position = Vec3(0.5, 0.1, 0.02);
  cube.size = 0.04;
  s.objects.push_back(cube);
  return s;
}

mpc::MpcSolution solved(double objective, double delta) {
  mpc::MpcSolution sol;
  sol.objective = objective;
  sol.objective_delta = delta;
  sol.status = mpc::SolveStatus::Optimal;
  sol.hold = false;
  sol.solve_time_s = 0.002;
  return sol;
}

mpc::MpcSolution infeasible() {
  mpc::MpcSolution sol;
  sol.status = mpc::SolveStatus::Infeasible;
  sol.hold = true;
  sol.message = "constraint 1 cannot be met";
  return sol;
}

Executive one_arm(Progression p = {}) { return Executive({""}, {tracker::GripperConfig{}}, p); }

/// A designer whose answers and failures are scripted; counts what it was asked.
class CountingDesigner : public Designer {
 public:
  std::vector<dialect::OdAnswer> revisions;  // returned in order by revise()
  bool fail_design = false;
  int designs = 0, revises = 0, feedbacks = 0;
  std::string last_problem, last_feedback;
  std::vector<std::string> last_grippers;

  Formulated design(const StepContext& ctx) override {
    ++designs;
    last_grippers = ctx.grippers;
    if (fail_design) throw InputError("the model answered nonsense");
    return compiled_by(CompiledBy::Designer, *ctx.step.od, ctx.scene);
  }
  Formulated revise(const StepContext& ctx, const std::string& problem) override {
    last_problem = problem;
    if (revises >= static_cast<int>(revisions.size())) throw InputError("no other answer");
    return compiled_by(CompiledBy::Designer, revisions[revises++], ctx.scene);
  }
  Formulated feedback(const StepContext& ctx, const std::string& text) override {
    ++feedbacks;
    last_feedback = text;
    if (text == "nonsense") throw InputError("feedback not understood");
    return compiled_by(CompiledBy::Designer,
                       answer("ca.norm_2(x - blue_cube.position - np.array([0, 0, 0.1]))**2"),
                       ctx.scene);
  }
  std::string describe() const override { return "counting"; }
};

std::vector<Event::Kind> kinds(const std::vector<Event>& events) {
  std::vector<Event::Kind> k;
  for (const auto& e : events) k.push_back(e.kind);
  return k;
}

TEST(Executive, AMotionStepEndsWhenTheObjectiveIsBelowEpsilonOne) {
  Executive ex = one_arm();
  ex.set_plan({motion("move above the blue cube"), motion("again")},
              std::make_shared<ScriptedDesigner>());
  Decision d = ex.decide(0.0, scene(), nullptr, 0);
  ASSERT_TRUE(d.formulation);
  EXPECT_TRUE(d.solve);
  EXPECT_FALSE(d.arms[0].hold);
  EXPECT_EQ(d.formulation_id, d.formulation->id);
  EXPECT_EQ(kinds(ex.take_events()),
            (std::vector{Event::Kind::StepStarted, Event::Kind::Formulated}));
  const int first = d.formulation_id;
  const mpc::MpcSolution far = solved(0.5, -0.1);
  d = ex.decide(0.05, scene(), &far, first);
  EXPECT_FALSE(d.formulation);
  EXPECT_EQ(ex.steps_done(), 0);
  const mpc::MpcSolution near = solved(1e-5, -1e-3);
  d = ex.decide(0.10, scene(), &near, first);
  EXPECT_EQ(ex.steps_done(), 1);
  ASSERT_TRUE(d.formulation);
  EXPECT_GT(d.formulation->id, first);
  const auto events = ex.take_events();
  ASSERT_GE(events.size(), 1u);
  EXPECT_EQ(events[0].kind, Event::Kind::StepEnded);
  EXPECT_EQ(events[0].text, "J <= eps1");
  EXPECT_EQ(ex.statistics().solves, 2);
}

TEST(Executive, ASmallDeltaEndsAStepOnlyAfterMinTimeAndEnoughSteps) {
  Progression p;
  p.delta_steps = 3;
  p.min_time = 0.3;
  Executive ex = one_arm(p);
  ex.set_plan({motion("a"), motion("b")}, std::make_shared<ScriptedDesigner>());
  const int id = ex.decide(0.0, scene(), nullptr, 0).formulation_id;
  const mpc::MpcSolution flat = solved(0.1, 1e-7);
  double t = 0.05;
  for (; t < 0.3; t += 0.05) ex.decide(t, scene(), &flat, id);
  EXPECT_EQ(ex.steps_done(), 0) << "before min_time";
  ex.decide(t, scene(), &flat, id);
  t += 0.05;
  ex.decide(t, scene(), &flat, id);
  EXPECT_EQ(ex.steps_done(), 0);
  ex.decide(t + 0.05, scene(), &flat, id);
  EXPECT_EQ(ex.steps_done(), 1);
}

TEST(Executive, AStepEndsAtTMaxWhateverTheSolverSays) {
  Progression p;
  p.max_time = 1.0;
  Executive ex = one_arm(p);
  ex.set_plan({motion("a")}, std::make_shared<ScriptedDesigner>());
  const int id = ex.decide(0.0, scene(), nullptr, 0).formulation_id;
  const mpc::MpcSolution busy = solved(1.0, -0.5);
  Decision d;
  for (double t = 0.05; t < 1.0 - 1e-9; t += 0.05) d = ex.decide(t, scene(), &busy, id);
  EXPECT_FALSE(d.finished);
  d = ex.decide(1.0, scene(), &busy, id);
  EXPECT_TRUE(d.finished);
  EXPECT_TRUE(d.arms[0].hold);
  EXPECT_FALSE(ex.code_failure());
  bool ended = false;
  for (const auto& e : ex.take_events())
    if (e.kind == Event::Kind::StepEnded) {
      ended = true;
      EXPECT_THAT(describe(e, ex.steps_total()), HasSubstr("t - t0 >= t_max"));
    }
  EXPECT_TRUE(ended);
}

TEST(Executive, ASolveOfAnOlderFormulationDoesNotCount) {
  Executive ex = one_arm();
  ex.set_plan({motion("a"), motion("b")}, std::make_shared<ScriptedDesigner>());
  const int id = ex.decide(0.0, scene(), nullptr, 0).formulation_id;
  const mpc::MpcSolution done = solved(0.0, 0.0);
  ex.decide(0.05, scene(), &done, id + 7);  // a stale report
  EXPECT_EQ(ex.steps_done(), 0);
  EXPECT_EQ(ex.statistics().solves, 0);
}

TEST(Executive, GripperStepsHoldTheArmAndEndWhenTheFingersSettle) {
  Executive ex = one_arm();
  ex.set_plan({gripper(GripperAction::Close), motion("lift")},
              std::make_shared<ScriptedDesigner>());
  Decision d = ex.decide(0.0, scene(0.08), nullptr, 0);
  EXPECT_FALSE(d.solve);
  EXPECT_TRUE(d.arms[0].hold);
  ASSERT_TRUE(d.arms[0].gripper);
  EXPECT_LT(d.arms[0].gripper->width, 0.01);
  // The fingers close on a 4 cm cube and stop there.
  double t = 0.05;
  for (double w = 0.07; w > 0.04; w -= 0.01, t += 0.05) ex.decide(t, scene(w), nullptr, 0);
  for (int i = 0; i < 6; ++i, t += 0.05) d = ex.decide(t, scene(0.04), nullptr, 0);
  EXPECT_EQ(ex.steps_done(), 1);
  EXPECT_TRUE(d.solve) << "the lift starts";
  EXPECT_THAT(ex.gripper_facts(scene(0.04))[0], HasSubstr("holding"));
}

TEST(Executive, AGripperThatNeverSettlesTimesOut) {
  Progression p;
  p.gripper_max_time = 0.5;
  Executive ex = one_arm(p);
  ex.set_plan({gripper(GripperAction::Close), motion("lift")},
              std::make_shared<ScriptedDesigner>());
  ex.decide(0.0, scene(0.08), nullptr, 0);
  double w = 0.08;
  for (double t = 0.05; t < 0.6; t += 0.05) ex.decide(t, scene(w -= 0.004), nullptr, 0);
  EXPECT_EQ(ex.steps_done(), 1);
  EXPECT_THAT(describe(ex.take_events()[1], 2), HasSubstr("gripper time out"));
}

// What the planning stage reports for a formulation that does not compile (its first solve).
mpc::MpcSolution rejected(const FormulationChange& f) {
  mpc::MpcSolution sol;
  sol.status = mpc::SolveStatus::Failed;
  sol.hold = true;
  sol.message = "the formulation does not compile: " + f.compile_error;
  return sol;
}

TEST(Executive, AnAnswerThatDoesNotCompileIsRevisedThenACodeFailureHoldsTheArms) {
  auto designer = std::make_shared<CountingDesigner>();
  designer->revisions = {answer("ca.norm_2(x - bleu_cube.position)**2")};
  Progression p;
  p.design_attempts = 2;
  Executive ex = one_arm(p);
  ex.set_plan({motion("a", "ca.norm_2(x - )")}, designer);
  // The executive compiles nothing: the answer goes out as the designer compiled it (here, with
  // its compile error), and the planning stage reports the error as the first solve.
  Decision d = ex.decide(0.0, scene(), nullptr, 0);
  ASSERT_TRUE(d.formulation);
  ASSERT_FALSE(d.formulation->compiled);
  EXPECT_THAT(d.formulation->compile_error, HasSubstr("objective"));
  EXPECT_TRUE(d.solve);
  const mpc::MpcSolution first = rejected(*d.formulation);
  d = ex.decide(0.05, scene(), &first, d.formulation_id);
  EXPECT_EQ(designer->revises, 1);
  EXPECT_THAT(designer->last_problem, HasSubstr("does not compile: objective"));
  ASSERT_TRUE(d.formulation) << "the revision";
  EXPECT_THAT(d.formulation->compile_error, HasSubstr("bleu_cube"));
  EXPECT_FALSE(ex.code_failure());
  const mpc::MpcSolution second = rejected(*d.formulation);
  d = ex.decide(0.10, scene(), &second, d.formulation_id);
  EXPECT_TRUE(d.finished);
  EXPECT_TRUE(ex.code_failure());
  EXPECT_TRUE(d.arms[0].hold);
  EXPECT_EQ(d.arms[0].reason, "no usable formulation");
  const auto events = ex.take_events();
  EXPECT_EQ(events.back().kind, Event::Kind::CodeFailure);
  EXPECT_THAT(events.back().text, HasSubstr("bleu_cube"));
  // Finished is final: later ticks keep holding.
  EXPECT_TRUE(ex.decide(0.15, scene(), nullptr, 0).arms[0].hold);
}

TEST(Executive, ScriptedAnswersAreCompiledByWhoeverCompilesInTheComposition) {
  Executive ex = one_arm();
  ex.set_plan({motion("a")}, std::make_shared<ScriptedDesigner>(CompiledBy::PlanningStage));
  std::uint64_t before = dialect::compile_count();
  Decision d = ex.decide(0.0, scene(), nullptr, 0);
  ASSERT_TRUE(d.formulation);
  EXPECT_FALSE(d.formulation->compiled) << "left to the planning stage (the MPC participant)";
  EXPECT_EQ(dialect::compile_count(), before);
  Executive one = one_arm();
  one.set_plan({motion("a")}, std::make_shared<ScriptedDesigner>());
  before = dialect::compile_count();
  d = one.decide(0.0, scene(), nullptr, 0);
  ASSERT_TRUE(d.formulation);
  ASSERT_TRUE(d.formulation->compiled) << "one process: the designer compiles";
  EXPECT_EQ(dialect::compile_count(), before + 1);
  EXPECT_EQ(d.formulation->compiled->scalar_equalities(), 0u);
}

TEST(Executive, ADesignerThatFailsIsACodeFailure) {
  auto designer = std::make_shared<CountingDesigner>();
  designer->fail_design = true;
  Executive ex = one_arm();
  ex.set_plan({motion("a")}, designer);
  const Decision d = ex.decide(0.0, scene(), nullptr, 0);
  EXPECT_TRUE(d.finished);
  EXPECT_TRUE(ex.code_failure());
  EXPECT_THAT(ex.take_events().back().text, HasSubstr("nonsense"));
}

TEST(Executive, AnInfeasibleFirstSolveIsSentBackToTheDesigner) {
  auto designer = std::make_shared<CountingDesigner>();
  designer->revisions = {answer("ca.norm_2(x - blue_cube.position)**2")};
  Executive ex = one_arm();
  ex.set_plan({motion("a", "ca.norm_2(x)**2")}, designer);
  const int id = ex.decide(0.0, scene(), nullptr, 0).formulation_id;
  const mpc::MpcSolution bad = infeasible();
  const Decision d = ex.decide(0.05, scene(), &bad, id);
  ASSERT_TRUE(d.formulation);
  EXPECT_GT(d.formulation->id, id);
  EXPECT_EQ(designer->revises, 1);
  EXPECT_THAT(designer->last_problem, HasSubstr("no feasible solution"));
  EXPECT_FALSE(ex.code_failure());
  // The revision is infeasible too: out of attempts.
  const Decision d2 = ex.decide(0.10, scene(), &bad, d.formulation->id);
  EXPECT_TRUE(d2.finished);
  EXPECT_TRUE(ex.code_failure());
}

TEST(Executive, AnInfeasibleSolveLaterInAStepOnlyHolds) {
  auto designer = std::make_shared<CountingDesigner>();
  Executive ex = one_arm();
  ex.set_plan({motion("a")}, designer);
  const int id = ex.decide(0.0, scene(), nullptr, 0).formulation_id;
  const mpc::MpcSolution ok = solved(0.5, -0.1), bad = infeasible();
  ex.decide(0.05, scene(), &ok, id);
  const Decision d = ex.decide(0.10, scene(), &bad, id);
  EXPECT_FALSE(d.finished);
  EXPECT_EQ(designer->revises, 0);
  EXPECT_EQ(ex.statistics().holds, 1);
  EXPECT_EQ(ex.take_events().back().kind, Event::Kind::SolveHold);
}

TEST(Executive, FeedbackReformulatesTheRunningStepAndRestartsItsClock) {
  auto designer = std::make_shared<CountingDesigner>();
  Progression p;
  p.max_time = 1.0;
  Executive ex = one_arm(p);
  ex.set_plan({motion("a")}, designer);
  const int id = ex.decide(0.0, scene(), nullptr, 0).formulation_id;
  const mpc::MpcSolution busy = solved(1.0, -0.5);
  ex.decide(0.8, scene(), &busy, id);
  ex.take_events();
  ex.feedback("nonsense");
  ex.feedback("stay 10 cm higher");
  const Decision d = ex.decide(0.85, scene(), &busy, id);
  ASSERT_TRUE(d.formulation);
  EXPECT_THAT(d.formulation->answer.objective, HasSubstr("0.1"));
  EXPECT_EQ(designer->feedbacks, 2);
  const auto events = ex.take_events();
  ASSERT_EQ(events.size(), 3u);  // ignored, formulated, reformulated
  EXPECT_THAT(events[0].text, HasSubstr("feedback ignored"));
  EXPECT_THAT(events[2].text, HasSubstr("stay 10 cm higher"));
  // t0 moved to 0.85: at 1.2 the step still runs.
  EXPECT_FALSE(ex.decide(1.2, scene(), &busy, d.formulation->id).finished);
  EXPECT_TRUE(ex.decide(1.9, scene(), &busy, d.formulation->id).finished);
}

TEST(Executive, ReplacingTheRemainingPlanStopsTheCurrentStep) {
  Executive ex = one_arm();
  ex.set_plan({motion("a"), motion("b"), motion("c")}, std::make_shared<ScriptedDesigner>());
  const int id = ex.decide(0.0, scene(), nullptr, 0).formulation_id;
  const mpc::MpcSolution busy = solved(1.0, -0.5);
  ex.decide(0.05, scene(), &busy, id);
  ex.replace_remaining({motion("x", "ca.norm_2(x - x0)**2")});
  const Decision d = ex.decide(0.10, scene(), &busy, id);
  ASSERT_TRUE(d.formulation);
  EXPECT_EQ(d.formulation->answer.objective, "ca.norm_2(x - x0)**2");
  EXPECT_EQ(ex.steps_done(), 0);
  EXPECT_EQ(ex.steps_total(), 1);
  const mpc::MpcSolution done = solved(0.0, 0.0);
  EXPECT_TRUE(ex.decide(0.15, scene(), &done, d.formulation->id).finished);
}

TEST(Executive, DesignersAreToldTheGripperFacts) {
  auto designer = std::make_shared<CountingDesigner>();
  Executive ex = one_arm();
  ex.set_plan({gripper(GripperAction::Close), motion("lift")}, designer);
  ex.decide(0.0, scene(0.08), nullptr, 0);
  // Closed all the way: nothing between the fingers.
  double t = 0.05;
  for (int i = 0; i < 12; ++i, t += 0.05) ex.decide(t, scene(0.001), nullptr, 0);
  ASSERT_EQ(designer->designs, 1);
  EXPECT_EQ(designer->last_grippers, std::vector<std::string>{"closed, empty"});
}

TEST(PlanningStage, CompilesWhatTheDesignerLeftOnceAndTakesACompiledFormulationAsItIs) {
  // Over DDS the planning stage (the MPC participant) is the one compiler.
  PlanningStage mpc({""}, mpc::MpcOptions{});
  Executive ex = one_arm();
  ex.set_plan({motion("a"), motion("b")},
              std::make_shared<ScriptedDesigner>(CompiledBy::PlanningStage));
  Decision d = ex.decide(0.0, scene(), nullptr, 0);
  std::uint64_t before = dialect::compile_count();
  const auto sol = mpc.plan(scene(), d);
  EXPECT_EQ(dialect::compile_count(), before + 1);
  ASSERT_TRUE(sol);
  EXPECT_FALSE(sol->hold) << sol->message;
  d = ex.decide(0.05, scene(), &*sol, d.formulation_id);
  ASSERT_FALSE(d.formulation);
  ASSERT_TRUE(d.solve);
  before = dialect::compile_count();
  EXPECT_TRUE(mpc.plan(scene(), d));
  EXPECT_EQ(dialect::compile_count(), before) << "compiled once per formulation, not per solve";
  // In one process the designer compiles, and the planning stage takes its formulation.
  PlanningStage here({""}, mpc::MpcOptions{});
  Executive one = one_arm();
  one.set_plan({motion("a")}, std::make_shared<ScriptedDesigner>());
  d = one.decide(0.0, scene(), nullptr, 0);
  before = dialect::compile_count();
  const auto taken = here.plan(scene(), d);
  EXPECT_EQ(dialect::compile_count(), before);
  ASSERT_TRUE(taken);
  EXPECT_FALSE(taken->hold) << taken->message;
  EXPECT_DOUBLE_EQ(taken->objective, sol->objective) << "the same formulation either way";
}

TEST(PlanningStage, AFormulationThatDoesNotCompileIsAHoldWithTheCompilersMessage) {
  // The same outcome whoever compiled it, so the executive's retry is the same in every
  // composition.
  for (const CompiledBy by : {CompiledBy::Designer, CompiledBy::PlanningStage}) {
    PlanningStage mpc({""}, mpc::MpcOptions{});
    Executive ex = one_arm();
    ex.set_plan({motion("a", "ca.norm_2(x - bleu_cube.position)**2")},
                std::make_shared<ScriptedDesigner>(by));
    const Decision d = ex.decide(0.0, scene(), nullptr, 0);
    const auto sol = mpc.plan(scene(), d);
    ASSERT_TRUE(sol);
    EXPECT_TRUE(sol->hold);
    EXPECT_EQ(sol->status, mpc::SolveStatus::Failed);
    EXPECT_THAT(sol->message, HasSubstr("the formulation does not compile: objective"));
    EXPECT_THAT(sol->message, HasSubstr("bleu_cube"));
    const Decision next = ex.decide(0.05, scene(), &*sol, d.formulation_id);
    ASSERT_TRUE(next.formulation) << "sent back to the designer: the plan file's answer again";
    const auto again = mpc.plan(scene(), next);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->message, sol->message);
    EXPECT_TRUE(ex.decide(0.10, scene(), &*again, next.formulation_id).finished);
    EXPECT_TRUE(ex.code_failure());
  }
}

TEST(Executive, BadCallsAreRefused) {
  EXPECT_THROW(Executive({}, {}), std::invalid_argument);
  EXPECT_THROW(Executive({"left", "right"}, {tracker::GripperConfig{}}), std::invalid_argument);
  Executive ex = one_arm();
  EXPECT_THROW(ex.set_plan({}, nullptr), std::invalid_argument);
  ex.set_plan({}, std::make_shared<ScriptedDesigner>());
  SceneState two = scene();
  two.arms.push_back(two.arms[0]);
  EXPECT_THROW(ex.decide(0.0, two, nullptr, 0), std::invalid_argument);
  EXPECT_TRUE(ex.decide(0.0, scene(), nullptr, 0).finished) << "an empty plan is done at once";
}

// ---- stale estimates -----------------------------------------------------------------------

SceneState with_stale_cube(double t, double seen_at) {
  SceneState s = scene();
  s.t = t;
  s.objects[0].stamp = seen_at;
  s.objects[0].stale = true;
  return s;
}

TEST(Executive, AStepOnAStaleEstimateDoesNotStartAndTheArmHoldsSayingWhy) {
  Executive ex = one_arm();
  ex.set_plan({motion("move above the blue cube")}, std::make_shared<ScriptedDesigner>());
  Decision d = ex.decide(1.0, with_stale_cube(1.0, 0.2), nullptr, 0);
  EXPECT_FALSE(d.formulation);
  EXPECT_FALSE(d.solve);
  ASSERT_EQ(d.arms.size(), 1u);
  EXPECT_TRUE(d.arms[0].hold);
  EXPECT_THAT(d.arms[0].reason, HasSubstr("blue_cube is stale (not observed for 0.8 s)"));
  auto events = ex.take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, Event::Kind::Waiting);
  // Still stale: it holds without repeating the event.
  d = ex.decide(1.05, with_stale_cube(1.05, 0.2), nullptr, 0);
  EXPECT_TRUE(d.arms[0].hold);
  EXPECT_TRUE(ex.take_events().empty());
  // Observed again: the step starts.
  SceneState fresh = scene();
  fresh.t = 1.1;
  d = ex.decide(1.1, fresh, nullptr, 0);
  ASSERT_TRUE(d.formulation);
  EXPECT_TRUE(d.solve);
  events = ex.take_events();
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events[0].kind, Event::Kind::Waiting);
  EXPECT_THAT(events[0].text, HasSubstr("resumed"));
  EXPECT_EQ(events[1].kind, Event::Kind::StepStarted);
}

TEST(Executive, ARunningStepGoesOnWhenItsObjectGoesStaleAndTheNextOneWaits) {
  Executive ex = one_arm();
  ex.set_plan({motion("move above the blue cube"), motion("move to the blue cube")},
              std::make_shared<ScriptedDesigner>());
  Decision d = ex.decide(0.0, scene(), nullptr, 0);
  ASSERT_TRUE(d.solve);
  const int id = d.formulation_id;
  // The arm hides the cube: the step it was formulated for runs on.
  const mpc::MpcSolution far = solved(0.5, -0.1);
  d = ex.decide(1.0, with_stale_cube(1.0, 0.2), &far, id);
  EXPECT_TRUE(d.solve);
  EXPECT_FALSE(d.arms[0].hold);
  // It ends; the next one names the stale cube and waits.
  const mpc::MpcSolution near = solved(1e-5, -1e-3);
  d = ex.decide(1.05, with_stale_cube(1.05, 0.2), &near, id);
  EXPECT_EQ(ex.steps_done(), 1);
  EXPECT_FALSE(d.formulation);
  EXPECT_FALSE(d.solve);
  EXPECT_TRUE(d.arms[0].hold);
  EXPECT_THAT(d.arms[0].reason, HasSubstr("stale"));
}

TEST(Executive, AStaleObjectTheStepDoesNotNameDoesNotHoldIt) {
  Executive ex = one_arm();
  ex.set_plan({motion("move the gripper up by 10 cm")}, std::make_shared<ScriptedDesigner>());
  const Decision d = ex.decide(1.0, with_stale_cube(1.0, 0.0), nullptr, 0);
  EXPECT_TRUE(d.solve);
  EXPECT_FALSE(d.arms[0].hold);
}

}  // namespace
}  // namespace narrate::episode
