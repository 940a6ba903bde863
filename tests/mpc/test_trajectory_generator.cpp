// The Trajectory Generator in closed loop on the point-mass model: targets reached, collision
// inequalities held at every gripper point along the executed path, the dual-arm distance
// kept, bounds respected, parameters updated without recompiling, and safe holds on failure.

#include <HSLLoader.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "mpc/scenarios.hpp"
#include "narrate/kkt/ma27_interface.hpp"
#include "narrate/mpc/trajectory_generator.hpp"

namespace narrate::mpc {
namespace {

dialect::Formulation compile_for(const dialect::OdAnswer& a, const SceneState& s) {
  return dialect::compile(a, dialect::Environment::from_scene(s));
}

// The stage functions [objective, equalities..., inequalities...] at the scene's state,
// evaluated by the generator's own compiled program (so gripper points are included).
std::vector<double> stage_values(const StageProgram& p, const SceneState& s) {
  symbolic::Evaluator ev(p.values(), 1);
  std::vector<double> in(p.layout().size());
  p.layout().fill(s, in);
  for (std::uint32_t i = 0; i < in.size(); ++i) ev.input(i)[0] = in[i];
  for (int v = 0; v < static_cast<int>(p.variables().size()); ++v) {
    const auto& lv = p.variables()[v];
    const ArmState& arm = s.arms[lv.arm];
    ev.input(p.variable_input(v))[0] = lv.component < 3 ? arm.position[lv.component] : arm.psi;
  }
  ev.run();
  std::vector<double> out;
  for (std::uint32_t k = 0; k < p.values()->num_outputs(); ++k) out.push_back(ev.output(k)[0]);
  return out;
}

TEST(TrajectoryGenerator, ReachesAboveTheBlueCubeAvoidingTheCubes) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    SceneState scene = scenarios::cubes(seed);
    TrajectoryGenerator tg;
    tg.set_formulation(compile_for(scenarios::above_blue_avoiding_cubes(), scene), {""});
    const auto& program = tg.program();
    ASSERT_EQ(program.num_inequalities(), 12);  // 4 cubes x 3 gripper points
    const Vec3 target = scene.object("blue_cube")->position + Vec3(0, 0, 0.04);
    for (int k = 0; k < 80; ++k) {
      const MpcSolution sol = tg.solve(scene);
      ASSERT_FALSE(sol.hold) << "seed " << seed << " step " << k << ": " << sol.message;
      ASSERT_LE(sol.arms[0].velocities[0].cwiseAbs().maxCoeff(), 0.2 + 1e-6);
      step_point_mass(scene, sol.arms, tg.options().dt);
      const auto values = stage_values(program, scene);
      for (int i = 0; i < program.num_inequalities(); ++i)
        ASSERT_LE(values[1 + i], 1e-4) << "seed " << seed << " step " << k << " constraint "
                                       << program.inequality_origins()[i].field << " point "
                                       << program.inequality_origins()[i].gripper_point;
      ASSERT_GE(scene.arms[0].position.z(), -1e-6);
    }
    EXPECT_LT((scene.arms[0].position - target).norm(), 0.005) << "seed " << seed;
  }
}

TEST(TrajectoryGenerator, DualArmKeepsTheDistanceWhileMoving) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    SceneState scene = scenarios::pan(seed);
    TrajectoryGenerator tg;
    tg.set_formulation(compile_for(scenarios::both_grippers_to_handles_keeping_distance(), scene),
                       scene.arm_names());
    const double d0 = (scene.arms[0].position - scene.arms[1].position).norm();
    const Vec3 start = scene.arms[0].position;
    for (int k = 0; k < 60; ++k) {
      const MpcSolution sol = tg.solve(scene);
      ASSERT_FALSE(sol.hold) << sol.message;
      step_point_mass(scene, sol.arms, tg.options().dt);
      const double d = (scene.arms[0].position - scene.arms[1].position).norm();
      ASSERT_NEAR(d, d0, 1e-3) << "seed " << seed << " step " << k;
    }
    EXPECT_GT((scene.arms[0].position - start).norm(), 0.05);  // it really moved
    EXPECT_LT((scene.arms[0].position - scene.object("pan_handle_left")->position).norm(), 0.01);
  }
}

TEST(TrajectoryGenerator, WarmStartReachesTheColdOptimum) {
  SceneState scene = scenarios::cubes(3);
  const auto f = compile_for(scenarios::above_blue_avoiding_cubes(), scene);
  TrajectoryGenerator warm, cold;
  warm.set_formulation(f, {""});
  cold.set_formulation(f, {""});
  for (int k = 0; k < 15; ++k) {
    const auto w = warm.solve(scene);
    cold.reset_warm_start();
    const auto c = cold.solve(scene);
    ASSERT_FALSE(w.hold);
    ASSERT_FALSE(c.hold);
    EXPECT_NEAR(w.objective, c.objective, 1e-5 + 1e-3 * c.objective) << "step " << k;
    step_point_mass(scene, w.arms, 0.05);
  }
}

// The arm far from where the last plan put it (pushed, or the tracker lagged): the shifted
// warm start is far from feasible, and with few iterations allowed it ends infeasible. Such a
// failed warm start is solved again cold from the measured state (whose zero-velocity guess
// is feasible), within the same solve, instead of holding.
TEST(TrajectoryGenerator, FailedWarmStartIsRetriedCold) {
  const Vec3 pushes[] = {{0.0, 0.0, 0.15}, {0.12, 0.0, 0.1}, {-0.1, 0.1, 0.12}, {0.0, -0.12, 0.2}};
  MpcOptions few;
  few.max_iterations = 15;
  int retried = 0;
  for (unsigned seed = 1; seed <= 4; ++seed)
    for (const Vec3& push : pushes) {
      SCOPED_TRACE("seed " + std::to_string(seed));
      SceneState scene = scenarios::cubes(seed);
      const auto f = compile_for(scenarios::above_blue_avoiding_cubes(), scene);
      TrajectoryGenerator tg(few), reference;
      tg.set_formulation(f, {""});
      reference.set_formulation(f, {""});
      for (int k = 0; k < 5; ++k) step_point_mass(scene, tg.solve(scene).arms, 0.05);
      scene.arms[0].position += push;
      const long before = tg.stats().cold_retries;
      const MpcSolution sol = tg.solve(scene);
      ASSERT_FALSE(sol.hold) << sol.message;  // retried or not, never a hold here
      if (tg.stats().cold_retries == before) continue;
      ++retried;
      EXPECT_GT(sol.iterations, few.max_iterations) << "both attempts are counted";
      ASSERT_TRUE(sol.status == SolveStatus::Optimal || sol.status == SolveStatus::Acceptable);
      const MpcSolution ref = reference.solve(scene);  // cold, from the same state
      ASSERT_FALSE(ref.hold);
      EXPECT_NEAR(sol.objective, ref.objective, 1e-5 + 1e-3 * ref.objective);
    }
  EXPECT_GT(retried, 0) << "premise: some warm start failed";
}

TEST(TrajectoryGenerator, OwnLinearSolverAgreesWithMumps) {
  for (unsigned seed = 1; seed <= 3; ++seed) {
    for (int which = 0; which < 2; ++which) {
      SceneState scene = which == 0 ? scenarios::cubes(seed) : scenarios::pan(seed);
      const auto answer = which == 0 ? scenarios::above_blue_avoiding_cubes()
                                     : scenarios::both_grippers_to_handles_keeping_distance();
      MpcOptions a, b;
      a.linear_solver = "ldl";
      b.linear_solver = "mumps";
      TrajectoryGenerator ta(a), tb(b);
      ta.set_formulation(compile_for(answer, scene), scene.arm_names());
      tb.set_formulation(compile_for(answer, scene), scene.arm_names());
      for (int k = 0; k < 5; ++k) {
        const auto sa = ta.solve(scene), sb = tb.solve(scene);
        ASSERT_FALSE(sa.hold);
        ASSERT_FALSE(sb.hold);
        EXPECT_NEAR(sa.objective, sb.objective, 1e-6 * (1 + sb.objective));
        for (std::size_t arm = 0; arm < sa.arms.size(); ++arm)
          EXPECT_LT((sa.arms[arm].positions.back() - sb.arms[arm].positions.back()).norm(), 1e-4);
        step_point_mass(scene, sa.arms, 0.05);
      }
    }
  }
}

TEST(TrajectoryGenerator, ParametersUpdateWithoutRecompiling) {
  SceneState scene = scenarios::cubes(2);
  dialect::OdAnswer a;
  a.objective = "ca.norm_2(x - red_cube.position - np.array([0, 0, 0.05]))**2";
  TrajectoryGenerator tg;
  tg.set_formulation(compile_for(a, scene), {""});
  const void* tape = tg.program().values().get();
  for (int k = 0; k < 60; ++k) step_point_mass(scene, tg.solve(scene).arms, 0.05);
  EXPECT_LT(
      (scene.arms[0].position - (scene.object("red_cube")->position + Vec3(0, 0, 0.05))).norm(),
      0.005);
  // The cube is moved (as perception would report); the same compiled program follows it.
  for (auto& o : scene.objects)
    if (o.name == "red_cube") o.position += Vec3(0.1, -0.05, 0.0);
  for (int k = 0; k < 60; ++k) step_point_mass(scene, tg.solve(scene).arms, 0.05);
  EXPECT_EQ(tg.program().values().get(), tape);
  EXPECT_LT(
      (scene.arms[0].position - (scene.object("red_cube")->position + Vec3(0, 0, 0.05))).norm(),
      0.005);
}

TEST(TrajectoryGenerator, TimeAdvancesAlongTheHorizon) {
  SceneState scene = scenarios::cubes(1);
  scene.arms[0].position = {0.3, 0.0, 0.3};
  dialect::OdAnswer a;
  a.objective = "(x[0] - (0.3 + 0.05 * t))**2 + (x[1])**2 + (x[2] - 0.3)**2";
  TrajectoryGenerator tg;
  tg.set_formulation(compile_for(a, scene), {""});
  const auto sol = tg.solve(scene);
  ASSERT_FALSE(sol.hold);
  // The target moves at 5 cm/s: the plan follows it, stage by stage.
  const auto& p = sol.arms[0].positions;
  EXPECT_NEAR(p.back().x() - p.front().x(), 0.05 * 0.05 * 14, 2e-3);
}

TEST(TrajectoryGenerator, VelocityNamesAndYaw) {
  SceneState scene = scenarios::cubes(1);
  scene.arms[0].position = {0.3, 0.0, 0.3};
  dialect::OdAnswer a;
  a.objective = "ca.sumsqr(dx - [0.1, 0, 0]) + (psi - 0.5)**2";
  TrajectoryGenerator tg;
  tg.set_formulation(compile_for(a, scene), {""});
  for (int k = 0; k < 40; ++k) {
    const auto sol = tg.solve(scene);
    ASSERT_FALSE(sol.hold);
    EXPECT_LE(std::fabs(sol.arms[0].yaw_rates[0]), 1.0 + 1e-6);
    step_point_mass(scene, sol.arms, 0.05);
  }
  EXPECT_NEAR(scene.arms[0].velocity.x(), 0.1, 2e-3);
  EXPECT_NEAR(scene.arms[0].psi, 0.5, 2e-2);
}

TEST(TrajectoryGenerator, InfeasibleFormulationHoldsWithoutNaN) {
  SceneState scene = scenarios::cubes(1);
  dialect::OdAnswer a;
  a.objective = "ca.sumsqr(x)";
  a.inequality_constraints = {"x[2] + 1"};  // z <= -1: below the table, impossible
  TrajectoryGenerator tg;
  tg.set_formulation(compile_for(a, scene), {""});
  const auto sol = tg.solve(scene);
  EXPECT_TRUE(sol.hold);
  EXPECT_NE(sol.status, SolveStatus::Optimal);
  EXPECT_FALSE(sol.message.empty());
  for (const auto& arm : sol.arms)
    for (std::size_t k = 0; k < arm.positions.size(); ++k) {
      EXPECT_TRUE(arm.positions[k].allFinite());
      EXPECT_EQ(arm.positions[k], scene.arms[0].position);
      EXPECT_EQ(arm.velocities[k], Vec3::Zero());
    }
  // After a failure, a good formulation solves again.
  tg.set_formulation(compile_for(scenarios::above_blue_avoiding_cubes(), scene), {""});
  EXPECT_FALSE(tg.solve(scene).hold);
}

TEST(TrajectoryGenerator, BadStateHolds) {
  SceneState scene = scenarios::cubes(1);
  TrajectoryGenerator tg;
  tg.set_formulation(compile_for(scenarios::above_blue_avoiding_cubes(), scene), {""});
  scene.arms[0].position.x() = std::nan("");
  const auto sol = tg.solve(scene);
  EXPECT_TRUE(sol.hold);
  EXPECT_NE(sol.message.find("no valid state"), std::string::npos);
  SceneState missing = scenarios::cubes(1);
  missing.objects.pop_back();  // orange_cube vanished from the scene
  const auto sol2 = tg.solve(missing);
  EXPECT_TRUE(sol2.hold);
  EXPECT_NE(sol2.message.find("orange_cube"), std::string::npos);
}

TEST(TrajectoryGenerator, SolveTimeLimitIsPerSolve) {
  // Regression: Ipopt 3.11's max_cpu_time counts from the first solve over ReOptimizeTNLP,
  // so after enough solves every solve stopped at once and returned its starting point.
  SceneState scene = scenarios::cubes(4);
  MpcOptions options;
  // The limit is ~100 cold solves, so a loaded machine cannot make one solve reach it, and the
  // loop runs on past four times the limit in all (Ipopt counted CPU time, here less than wall).
  options.max_solve_time_s = 0.5;
  TrajectoryGenerator tg(options);
  tg.set_formulation(compile_for(scenarios::above_blue_avoiding_cubes(), scene), {""});
  double total = 0.0;
  int solves = 0;
  for (; total < 2.0 && solves < 10000; ++solves) {
    tg.reset_warm_start();
    const auto sol = tg.solve(scene);
    total += sol.solve_time_s;
    ASSERT_EQ(sol.status, SolveStatus::Optimal) << "solve " << solves << " after " << total << " s";
    ASSERT_GT(sol.iterations, 0);
  }
  EXPECT_GE(total, 2.0) << "the solves never added up to four times the limit (" << solves << ")";
}

TEST(TrajectoryGenerator, ExhaustedTimeBudgetStillGivesASafePlan) {
  SceneState scene = scenarios::cubes(4);
  MpcOptions options;
  options.max_solve_time_s = 1e-7;
  TrajectoryGenerator tg(options);
  tg.set_formulation(compile_for(scenarios::above_blue_avoiding_cubes(), scene), {""});
  const auto sol = tg.solve(scene);
  EXPECT_EQ(sol.status, SolveStatus::MaxIterations);
  for (const auto& arm : sol.arms)
    for (const auto& v : arm.velocities) {
      ASSERT_TRUE(v.allFinite());
      EXPECT_LE(v.cwiseAbs().maxCoeff(), 0.2 + 1e-6);
    }
  EXPECT_LE(sol.max_violation, 1e-4);
}

TEST(TrajectoryGenerator, ObjectiveOnlyDropsTheConstraints) {
  SceneState scene = scenarios::cubes(1);
  MpcOptions options;
  options.objective_only = true;
  TrajectoryGenerator tg(options);
  tg.set_formulation(compile_for(scenarios::above_blue_avoiding_cubes(), scene), {""});
  EXPECT_EQ(tg.program().num_inequalities(), 0);
  EXPECT_FALSE(tg.solve(scene).hold);
}

// Makes the project's KKT solver fail inside Ipopt for the next `count` calls: Ipopt gets the
// real entry points, but one call sees a corrupted copy of the work arrays, as a foreign caller
// would leave them (the solver must notice, and the MPC must fall back to MUMPS).
class KktFailure {
 public:
  enum class Mode { ForeignFactors, ForeignOrder };
  KktFailure(Mode mode, int count) {
    mode_ = mode;
    remaining_ = count;
    LSL_setMA27(&kkt::ma27::analyse, &factorize, &solve, &kkt::ma27::initialize);
  }
  ~KktFailure() {
    LSL_setMA27(&kkt::ma27::analyse, &kkt::ma27::factorize, &kkt::ma27::solve,
                &kkt::ma27::initialize);
  }
  static int remaining() { return remaining_; }

 private:
  static void factorize(int* n, int* nz, const int* irn, const int* icn, double* a, int* la,
                        int* iw, int* liw, int* ikeep, int* nsteps, int* maxfrt, int* iw1,
                        int* icntl, double* cntl, int* info) {
    std::vector<int> foreign(ikeep, ikeep + 3 * *n);
    const bool fail = mode_ == Mode::ForeignOrder && remaining_ > 0;
    if (fail) {
      --remaining_;
      std::fill(foreign.begin(), foreign.end(), 3);
    }
    kkt::ma27::factorize(n, nz, irn, icn, a, la, iw, liw, fail ? foreign.data() : ikeep, nsteps,
                         maxfrt, iw1, icntl, cntl, info);
  }
  static void solve(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt,
                    double* rhs, int* iw1, int* nsteps, int* icntl, double* cntl) {
    std::vector<int> foreign(iw, iw + *liw);
    const bool fail = mode_ == Mode::ForeignFactors && remaining_ > 0;
    if (fail) {
      --remaining_;
      foreign[0] = 0;  // the header of someone else's arrays
    }
    kkt::ma27::solve(n, a, la, fail ? foreign.data() : iw, liw, w, maxfrt, rhs, iw1, nsteps, icntl,
                     cntl);
  }
  static inline Mode mode_ = Mode::ForeignFactors;
  static inline int remaining_ = 0;
};

TEST(TrajectoryGenerator, FailedKktSolverFallsBackToMumpsOnceCounted) {
  auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
  const auto previous_logger = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("test", sink));
  for (const auto mode : {KktFailure::Mode::ForeignFactors, KktFailure::Mode::ForeignOrder}) {
    SCOPED_TRACE(mode == KktFailure::Mode::ForeignFactors ? "foreign factors" : "foreign order");
    SceneState scene = scenarios::cubes(2);
    MpcOptions with_mumps;
    with_mumps.linear_solver = "mumps";
    TrajectoryGenerator tg, reference(with_mumps);
    const auto f = compile_for(scenarios::above_blue_avoiding_cubes(), scene);
    tg.set_formulation(f, {""});
    reference.set_formulation(f, {""});
    int fallbacks_seen = 0;
    for (int k = 0; k < 8; ++k) {
      std::optional<KktFailure> failure;
      if (k == 3 || k == 5) failure.emplace(mode, 1);
      const MpcSolution sol = tg.solve(scene), ref = reference.solve(scene);
      if (failure) {
        ASSERT_EQ(KktFailure::remaining(), 0) << "premise: the failure happened";
      }
      ASSERT_FALSE(sol.hold) << "step " << k << ": " << sol.message;
      ASSERT_FALSE(ref.hold);
      EXPECT_EQ(sol.kkt_fallback, failure.has_value()) << "step " << k;
      fallbacks_seen += sol.kkt_fallback ? 1 : 0;
      // Retried with MUMPS from the same guess: the plan MUMPS makes.
      EXPECT_NEAR(sol.objective, ref.objective, 1e-6 * (1 + ref.objective)) << "step " << k;
      EXPECT_LT((sol.arms[0].positions.back() - ref.arms[0].positions.back()).norm(), 1e-4);
      step_point_mass(scene, sol.arms, 0.05);
    }
    EXPECT_EQ(fallbacks_seen, 2);
    EXPECT_EQ(tg.stats().kkt_fallbacks, 2);
    EXPECT_EQ(tg.stats().solves, 8);
    EXPECT_EQ(reference.stats().kkt_fallbacks, 0);
  }
  // Logged once per generator (two generators failed, two times each).
  int warnings = 0;
  for (const auto& line : sink->last_formatted())
    warnings += line.find("retried with MUMPS") != std::string::npos ? 1 : 0;
  spdlog::set_default_logger(previous_logger);
  EXPECT_EQ(warnings, 2);
}

TEST(TrajectoryGenerator, RejectsBadOptions) {
  MpcOptions bad;
  bad.horizon = 0;
  EXPECT_THROW(TrajectoryGenerator{bad}, std::invalid_argument);
  MpcOptions solver;
  solver.linear_solver = "magic";
  EXPECT_THROW(TrajectoryGenerator{solver}, std::invalid_argument);
  MpcOptions extra;
  extra.solver_options = {{"no_such_option", "1"}};
  EXPECT_THROW(TrajectoryGenerator{extra}, std::invalid_argument);
  extra.solver_options = {{"max_iter", "-3"}};
  EXPECT_THROW(TrajectoryGenerator{extra}, std::invalid_argument);
  extra.solver_options = {{"max_iter", "50"}, {"tol", "1e-7"}, {"mu_strategy", "monotone"}};
  EXPECT_NO_THROW(TrajectoryGenerator{extra});
}

}  // namespace
}  // namespace narrate::mpc
