// Trajectory Generator benchmark: 1000 receding-horizon steps of (a) one arm above the blue cube
// avoiding the cubes and (b) two arms to the pan handles keeping their distance, with median
// and p99 solve times; then the compiled dialect's function + derivative evaluation against
// hand-written C++ of the same functions. Run: make bench (or build/tests/narrate_bench_mpc).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "mpc/scenarios.hpp"
#include "narrate/mpc/trajectory_generator.hpp"

namespace {

using namespace narrate;

struct LoopStats {
  std::vector<double> all, warm, cold, iterating;  // iterating: solves that took >= 1 iteration
  int holds = 0, steps = 0, moving = 0;  // moving: some arm commanded faster than 1 mm/s
  double iterations = 0.0;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5))];
}

template <class MakeScene>
LoopStats closed_loop(MakeScene make_scene, const dialect::OdAnswer& answer, int episodes,
                      int steps) {
  LoopStats st;
  mpc::TrajectoryGenerator tg;
  for (int e = 0; e < episodes; ++e) {
    SceneState scene = make_scene(static_cast<unsigned>(e + 1));
    tg.set_formulation(dialect::compile(answer, dialect::Environment::from_scene(scene)),
                       scene.arm_names());
    for (int k = 0; k < steps; ++k) {
      const auto sol = tg.solve(scene);
      st.all.push_back(sol.solve_time_s);
      (k == 0 ? st.cold : st.warm).push_back(sol.solve_time_s);
      if (sol.iterations > 0) st.iterating.push_back(sol.solve_time_s);
      bool moves = false;
      for (const auto& arm : sol.arms) moves = moves || arm.velocities[0].norm() > 1e-3;
      st.moving += moves ? 1 : 0;
      st.holds += sol.hold ? 1 : 0;
      st.iterations += sol.iterations;
      ++st.steps;
      mpc::step_point_mass(scene, sol.arms, tg.options().dt);
    }
  }
  st.iterations /= st.steps;
  return st;
}

void print_loop(const char* name, const LoopStats& s, double target_ms) {
  std::printf("%s\n  all %d steps (%d with the arms moving): median %.3f ms, p99 %.3f ms, max %.3f ms, mean iterations %.2f, "
              "holds %d (target median <= %.0f ms: %s)\n"
              "  warm-started: median %.3f ms, p99 %.3f ms | cold (first of each episode): "
              "median %.3f ms\n"
              "  the %zu solves that needed >= 1 iteration: median %.3f ms, p99 %.3f ms\n",
              name, s.steps, s.moving, quantile(s.all, 0.5) * 1e3, quantile(s.all, 0.99) * 1e3,
              quantile(s.all, 1.0) * 1e3, s.iterations, s.holds, target_ms,
              quantile(s.all, 0.5) * 1e3 <= target_ms ? "met" : "NOT met",
              quantile(s.warm, 0.5) * 1e3, quantile(s.warm, 0.99) * 1e3,
              quantile(s.cold, 0.5) * 1e3, s.iterating.size(), quantile(s.iterating, 0.5) * 1e3,
              quantile(s.iterating, 0.99) * 1e3);
}

// ---------------------------------------------------------------------------------------------
// Evaluation: the compiled stage program of scenario (a) against hand-written C++.

constexpr int kStages = 15;

struct EvalFixture {
  SceneState scene = scenarios::cubes(7);
  dialect::Formulation formulation =
      dialect::compile(scenarios::above_blue_avoiding_cubes(), dialect::Environment::from_scene(scene));
  mpc::StageOptions options;
  mpc::StageProgram program{formulation, {""}, options};
  symbolic::Evaluator first{program.first_order(), kStages};
  symbolic::Evaluator second{program.second_order(), kStages};
  // Per-stage state and multipliers, shared by both implementations.
  std::vector<std::array<double, 4>> state;  // x, y, z, psi
  std::vector<double> lambda;                // 12 per stage
  double sigma = 0.7;

  EvalFixture() {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    for (int k = 0; k < kStages; ++k) {
      state.push_back({0.45 + u(rng), 0.03 + u(rng), 0.06 + u(rng), 0.3 + u(rng)});
      for (int i = 0; i < program.num_inequalities(); ++i) lambda.push_back(0.5 + u(rng));
    }
    std::vector<double> in(program.layout().size());
    program.layout().fill(scene, in);
    for (symbolic::Evaluator* ev : {&first, &second})
      for (std::uint32_t i = 0; i < in.size(); ++i) std::fill_n(ev->input(i), kStages, in[i]);
    for (symbolic::Evaluator* ev : {&first, &second}) {
      for (int v = 0; v < 4; ++v)
        for (int k = 0; k < kStages; ++k) ev->input(program.variable_input(v))[k] = state[k][v];
    }
    std::fill_n(second.input(program.objective_factor_input()), kStages, sigma);
    for (int i = 0; i < program.num_inequalities(); ++i)
      for (int k = 0; k < kStages; ++k)
        second.input(program.multiplier_input(i))[k] = lambda[k * program.num_inequalities() + i];
  }

  void run_tapes() {
    first.run();
    second.run();
  }
};

// Hand-written: f = |x - p|^2, g_ij = r_i - |x + R(psi) o_j - c_i|, their gradients and the
// Lagrangian Hessian sigma * H_f + sum lambda_ij H_gij, for every stage.
struct HandWritten {
  double target[3];
  double centre[4][3];
  double radius[4];
  double points[3][3];
  // outputs per stage
  double f[kStages], fx[kStages][3];
  double g[kStages][12], gx[kStages][12][4];
  double h[kStages][10];  // lower triangle of the 4x4 Hessian, row-major (00,10,11,20,21,22,30,31,32,33)

  explicit HandWritten(const EvalFixture& fx_) {
    const auto& s = fx_.scene;
    const auto* blue = s.object("blue_cube");
    target[0] = blue->position.x();
    target[1] = blue->position.y();
    target[2] = blue->position.z() + blue->size;
    const char* names[4] = {"blue_cube", "red_cube", "green_cube", "orange_cube"};
    for (int i = 0; i < 4; ++i) {
      const auto* o = s.object(names[i]);
      for (int c = 0; c < 3; ++c) centre[i][c] = o->position[c];
      radius[i] = (i == 0 ? 1.0 : 1.5) * o->size;
    }
    for (int j = 0; j < 3; ++j)
      for (int c = 0; c < 3; ++c) points[j][c] = fx_.options.gripper_points[j][c];
  }

  void run(const EvalFixture& e) {
    for (int k = 0; k < kStages; ++k) {
      const double x = e.state[k][0], y = e.state[k][1], z = e.state[k][2], psi = e.state[k][3];
      const double cp = std::cos(psi), sp = std::sin(psi);
      const double ex = x - target[0], ey = y - target[1], ez = z - target[2];
      f[k] = ex * ex + ey * ey + ez * ez;
      fx[k][0] = 2 * ex;
      fx[k][1] = 2 * ey;
      fx[k][2] = 2 * ez;
      const double sg = e.sigma;
      double H[10] = {2 * sg, 0, 2 * sg, 0, 0, 2 * sg, 0, 0, 0, 0};
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 3; ++j) {
          const int r = 3 * i + j;
          const double lam = e.lambda[k * 12 + r];
          const double ox = points[j][0], oy = points[j][1], oz = points[j][2];
          const double dx = x + cp * ox - sp * oy - centre[i][0];
          const double dy = y + sp * ox + cp * oy - centre[i][1];
          const double dz = z + oz - centre[i][2];
          const double n2 = dx * dx + dy * dy + dz * dz, n = std::sqrt(n2), inv = 1.0 / n;
          g[k][r] = radius[i] - n;
          gx[k][r][0] = -dx * inv;
          gx[k][r][1] = -dy * inv;
          gx[k][r][2] = -dz * inv;
          const double ax = -sp * ox - cp * oy, ay = cp * ox - sp * oy;  // d(R o)/d psi
          const double de = dx * ax + dy * ay;
          gx[k][r][3] = -de * inv;
          const double li = lam * inv, li3 = li / n2;
          // -(I - d d^T / n^2) / n
          H[0] += -li + li3 * dx * dx;
          H[1] += li3 * dx * dy;
          H[2] += -li + li3 * dy * dy;
          H[3] += li3 * dx * dz;
          H[4] += li3 * dy * dz;
          H[5] += -li + li3 * dz * dz;
          if (ox != 0.0 || oy != 0.0) {
            H[6] += -li * ax + li3 * dx * de;
            H[7] += -li * ay + li3 * dy * de;
            H[8] += li3 * dz * de;
            const double bx = -cp * ox + sp * oy, by = -sp * ox - cp * oy;  // d2(R o)/d psi2
            H[9] += -li * (ax * ax + ay * ay + dx * bx + dy * by) + li3 * de * de;
          }
        }
      std::copy(H, H + 10, h[k]);
    }
  }
};

// Both implementations compute the same numbers (so the timing compares like with like).
double check_agreement(EvalFixture& e, HandWritten& hw) {
  e.run_tapes();
  hw.run(e);
  double worst = 0.0;
  auto cmp = [&](double a, double b) { worst = std::max(worst, std::fabs(a - b) / (1 + std::fabs(b))); };
  const int ni = e.program.num_inequalities();
  for (int k = 0; k < kStages; ++k) {
    cmp(e.first.output(0)[k], hw.f[k]);
    for (int r = 0; r < ni; ++r) cmp(e.first.output(1 + r)[k], hw.g[k][r]);
    const auto& jac = e.program.jacobian_entries();
    for (std::size_t q = 0; q < jac.size(); ++q) {
      const double v = e.first.output(static_cast<std::uint32_t>(1 + ni + q))[k];
      const int fn = jac[q].function, var = jac[q].variable;
      cmp(v, fn == 0 ? hw.fx[k][var] : hw.gx[k][fn - 1][var]);
    }
    const auto& hess = e.program.hessian_entries();
    for (std::size_t q = 0; q < hess.size(); ++q) {
      const int r = hess[q].row, c = hess[q].col;
      cmp(e.second.output(static_cast<std::uint32_t>(q))[k], hw.h[k][r * (r + 1) / 2 + c]);
    }
  }
  return worst;
}

void BM_CompiledDialect(benchmark::State& state) {
  EvalFixture e;
  for (auto _ : state) {
    e.run_tapes();
    benchmark::DoNotOptimize(e.second.output(0)[0]);
  }
}
BENCHMARK(BM_CompiledDialect);

void BM_HandWritten(benchmark::State& state) {
  EvalFixture e;
  HandWritten hw(e);
  for (auto _ : state) {
    hw.run(e);
    benchmark::DoNotOptimize(hw.h[kStages - 1][9]);
  }
}
BENCHMARK(BM_HandWritten);

// Median of repeated timings, both measured in this one run.
template <class F>
double median_ns(F&& f, int reps = 301, int inner = 200) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < inner; ++i) f();
    t.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / inner);
  }
  return quantile(t, 0.5);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  std::printf("Trajectory Generator: N = 15, dt = 0.05 s, 40 episodes x 25 receding-horizon steps "
              "(each episode starts cold)\n");
  const auto a = closed_loop(scenarios::cubes, scenarios::above_blue_avoiding_cubes(), 40, 25);
  print_loop("(a) one arm, 4 collision constraints x 3 pts", a, 2.0);
  const auto b = closed_loop(scenarios::pan, scenarios::both_grippers_to_handles_keeping_distance(), 40, 25);
  print_loop("(b) two arms, distance-keeping equality", b, 5.0);

  EvalFixture e;
  HandWritten hw(e);
  const double disagreement = check_agreement(e, hw);
  const double compiled = median_ns([&] { e.run_tapes(); });
  const double hand = median_ns([&] { hw.run(e); });
  std::printf("evaluation of (a), 15 stages, values + Jacobian + Lagrangian Hessian: compiled "
              "%.0f ns, hand-written %.0f ns, ratio %.2f (target <= 2.00: %s; max relative "
              "difference %.1e)\n",
              compiled, hand, compiled / hand, compiled / hand <= 2.0 ? "met" : "NOT met",
              disagreement);
  std::printf("tape sizes: first order %zu instructions, second order %zu instructions\n",
              e.program.first_order()->num_instructions(), e.program.second_order()->num_instructions());
  std::fflush(stdout);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return disagreement < 1e-9 ? 0 : 1;
}
