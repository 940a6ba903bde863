// Trajectory Generator benchmark: receding-horizon episodes of (a) one arm above the blue cube
// avoiding the cubes, (b) two arms to the pan handles keeping their distance and (c) two arms
// carrying the pan around a kettle keeping their distance (Cook Steak / Move Wet), with the
// solves that iterate and the zero-iteration solves (already optimal after the warm start)
// apart; then the compiled dialect's function + derivative evaluation against hand-written C++
// of the same functions. Run: make bench (or build/tests/narrate_bench_mpc --help).

#include <HSLLoader.h>
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>
#include <random>
#include <string>
#include <utility>

#include "kkt/minimum_degree_reference.hpp"
#include "ldl_core.hpp"  // the KKT solver's internal steps (pipeline/kkt/src)
#include "mpc/scenarios.hpp"
#include "narrate/kkt/ipopt_ma27.hpp"
#include "narrate/kkt/ma27_interface.hpp"
#include "narrate/mpc/trajectory_generator.hpp"

namespace {

using namespace narrate;

// CPU time of this thread: on a shared machine it counts only the time the solve really ran.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct LoopStats {
  std::vector<double> all, cold, iterating, zero;  // zero: solves that needed no iteration
  std::vector<double> per_iteration;               // solve time / iterations, iterating solves
  std::vector<double> cpu_iterating, cpu_zero, cpu_cold;   // this thread's CPU time of the same
  std::vector<double> warm_iterating, cpu_warm_iterating;  // iterating solves after the first
  long cold_iterations = 0;
  int holds = 0, steps = 0, moving = 0;  // moving: some arm commanded faster than 1 mm/s
  long iterations = 0;
  long kkt_fallbacks = 0;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1,
                    static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5))];
}

/// A benchmark scenario: scene generator, OD answer and the targets on iterating solves.
struct Scenario {
  char key;
  const char* name;
  SceneState (*scene)(unsigned);
  dialect::OdAnswer answer;
  double target_median_ms;
  double target_p99_ms;  // 0: none
};

std::vector<Scenario> scenarios_all() {
  return {{'a', "(a) one arm, 4 collision constraints x 3 gripper points", scenarios::cubes,
           scenarios::above_blue_avoiding_cubes(), 1.0, 4.0},
          {'b', "(b) two arms to the handles, distance-keeping equality", scenarios::pan,
           scenarios::both_grippers_to_handles_keeping_distance(), 2.5, 0.0},
          {'c',
           "(c) two arms carry the pan: distance equality, 3 collision constraints (Cook Steak / "
           "Move Wet)",
           scenarios::carry_pan, scenarios::carry_pan_to_burner_around_kettle(), 2.5, 0.0}};
}

/// Solver settings under test: a label and MpcOptions overrides (Ipopt options, or the
/// MpcOptions linear_solver=ldl|mumps, max_solve_time_s, cold_mu_init, warm_mu_init).
struct Config {
  std::string label = "default";
  std::vector<std::pair<std::string, std::string>> options;
};

mpc::MpcOptions options_of(const Config& c) {
  mpc::MpcOptions o;
  for (const auto& [name, value] : c.options) {
    if (name == "linear_solver")
      o.linear_solver = value;
    else if (name == "max_solve_time_s")
      o.max_solve_time_s = std::stod(value);  // under valgrind
    else if (name == "cold_mu_init")
      o.cold_mu_init = std::stod(value);
    else if (name == "warm_mu_init")
      o.warm_mu_init = std::stod(value);
    else
      o.solver_options.emplace_back(name, value);
  }
  return o;
}

// One episode: `steps` receding-horizon solves from the scenario's cold start.
void run_episode(mpc::TrajectoryGenerator& tg, const Scenario& sc, unsigned seed, int steps,
                 LoopStats& st) {
  SceneState scene = sc.scene(seed);
  tg.set_formulation(dialect::compile(sc.answer, dialect::Environment::from_scene(scene)),
                     scene.arm_names());
  const long fallbacks_before = tg.stats().kkt_fallbacks;
  for (int k = 0; k < steps; ++k) {
    const double cpu0 = thread_cpu_s();
    const auto sol = tg.solve(scene);
    const double cpu = thread_cpu_s() - cpu0;
    st.all.push_back(sol.solve_time_s);
    if (k == 0) {
      st.cold.push_back(sol.solve_time_s);
      st.cpu_cold.push_back(cpu);
      st.cold_iterations += sol.iterations;
    }
    if (sol.iterations > 0) {
      st.iterating.push_back(sol.solve_time_s);
      st.per_iteration.push_back(sol.solve_time_s / sol.iterations);
      st.cpu_iterating.push_back(cpu);
      if (k > 0) {
        st.warm_iterating.push_back(sol.solve_time_s);
        st.cpu_warm_iterating.push_back(cpu);
      }
    } else {
      st.zero.push_back(sol.solve_time_s);
      st.cpu_zero.push_back(cpu);
    }
    bool moves = false;
    for (const auto& arm : sol.arms) moves = moves || arm.velocities[0].norm() > 1e-3;
    st.moving += moves ? 1 : 0;
    st.holds += sol.hold ? 1 : 0;
    st.iterations += sol.iterations;
    ++st.steps;
    mpc::step_point_mass(scene, sol.arms, tg.options().dt);
  }
  st.kkt_fallbacks += tg.stats().kkt_fallbacks - fallbacks_before;
}

void print_loop(const Scenario& sc, const Config& c, const LoopStats& s) {
  const double med = quantile(s.iterating, 0.5) * 1e3, p99 = quantile(s.iterating, 0.99) * 1e3;
  const bool met =
      med <= sc.target_median_ms && (sc.target_p99_ms <= 0.0 || p99 <= sc.target_p99_ms);
  char target[96];
  if (sc.target_p99_ms > 0.0)
    std::snprintf(target, sizeof target, "median <= %.1f ms, p99 <= %.0f ms", sc.target_median_ms,
                  sc.target_p99_ms);
  else
    std::snprintf(target, sizeof target, "median <= %.1f ms", sc.target_median_ms);
  std::printf(
      "%s [%s]\n"
      "  iterating solves: %zu, median %.3f ms, p99 %.3f ms, max %.3f ms, mean iterations %.2f, "
      "median per iteration %.3f ms (target %s: %s)\n"
      "  zero-iteration solves: %zu, median %.3f ms, p99 %.3f ms\n"
      "  thread CPU time: iterating median %.3f ms, p99 %.3f ms; zero-iteration median %.3f ms\n"
      "  warm-started iterating solves (all but the first of each episode): %zu, median %.3f ms, "
      "p99 %.3f ms (CPU median %.3f ms, p99 %.3f ms)\n"
      "  cold solves (first of each episode): median %.3f ms (CPU %.3f ms), mean iterations %.1f\n"
      "  all %d steps (%d with the arms moving): median %.3f ms, p99 %.3f ms; holds %d, KKT "
      "fallbacks to MUMPS %ld\n",
      sc.name, c.label.c_str(), s.iterating.size(), med, p99, quantile(s.iterating, 1.0) * 1e3,
      s.iterating.empty() ? 0.0 : static_cast<double>(s.iterations) / s.iterating.size(),
      quantile(s.per_iteration, 0.5) * 1e3, target, met ? "met" : "NOT met", s.zero.size(),
      quantile(s.zero, 0.5) * 1e3, quantile(s.zero, 0.99) * 1e3,
      quantile(s.cpu_iterating, 0.5) * 1e3, quantile(s.cpu_iterating, 0.99) * 1e3,
      quantile(s.cpu_zero, 0.5) * 1e3, s.warm_iterating.size(),
      quantile(s.warm_iterating, 0.5) * 1e3, quantile(s.warm_iterating, 0.99) * 1e3,
      quantile(s.cpu_warm_iterating, 0.5) * 1e3, quantile(s.cpu_warm_iterating, 0.99) * 1e3,
      quantile(s.cold, 0.5) * 1e3, quantile(s.cpu_cold, 0.5) * 1e3,
      s.cold.empty() ? 0.0 : static_cast<double>(s.cold_iterations) / s.cold.size(), s.steps,
      s.moving, quantile(s.all, 0.5) * 1e3, quantile(s.all, 0.99) * 1e3, s.holds, s.kkt_fallbacks);
}

// ---------------------------------------------------------------------------------------------
// Evaluation: the compiled stage program of scenario (a) against hand-written C++.

constexpr int kStages = 15;

struct EvalFixture {
  SceneState scene = scenarios::cubes(7);
  dialect::Formulation formulation = dialect::compile(scenarios::above_blue_avoiding_cubes(),
                                                      dialect::Environment::from_scene(scene));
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
  double h[kStages]
          [10];  // lower triangle of the 4x4 Hessian, row-major (00,10,11,20,21,22,30,31,32,33)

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
  auto cmp = [&](double a, double b) {
    worst = std::max(worst, std::fabs(a - b) / (1 + std::fabs(b)));
  };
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
    t.push_back(
        std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() /
        inner);
  }
  return quantile(t, 0.5);
}

// ---------------------------------------------------------------------------------------------
// KKT ordering: SuiteSparse's AMD (with the constraint rows delayed, what the solver uses)
// against the solver's former own minimum degree, on KKT matrices Ipopt really factorizes in
// the scenarios above (captured through Ipopt's LSL_setMA27 hook).

struct CapturedKkt {
  int n = 0, nz = 0;
  std::vector<int> irn, icn;
  std::vector<double> a;
};
std::vector<CapturedKkt> g_captured;
std::size_t g_capture_at = 0;  // which factorization of the episode to keep
std::size_t g_factorizations = 0;

void capturing_factorize(int* n, int* nz, const int* irn, const int* icn, double* a, int* la,
                         int* iw, int* liw, int* ikeep, int* nsteps, int* maxfrt, int* iw1,
                         int* icntl, double* cntl, int* info) {
  if (g_factorizations++ == g_capture_at)
    g_captured.push_back({*n, *nz, std::vector<int>(irn, irn + *nz),
                          std::vector<int>(icn, icn + *nz), std::vector<double>(a, a + *nz)});
  kkt::ma27::factorize(n, nz, irn, icn, a, la, iw, liw, ikeep, nsteps, maxfrt, iw1, icntl, cntl,
                       info);
}

// The first KKT matrix Ipopt factorizes from the 4th step of a scenario's first episode on (a
// warm-started solve, as most are).
CapturedKkt capture_kkt(const Scenario& sc) {
  mpc::TrajectoryGenerator tg;  // installs the solver; the capture replaces its factorization
  LSL_setMA27(&kkt::ma27::analyse, &capturing_factorize, &kkt::ma27::solve, &kkt::ma27::initialize);
  g_captured.clear();
  g_capture_at = std::numeric_limits<std::size_t>::max();
  g_factorizations = 0;
  SceneState scene = sc.scene(1);
  tg.set_formulation(dialect::compile(sc.answer, dialect::Environment::from_scene(scene)),
                     scene.arm_names());
  for (int k = 0; k < 25 && g_captured.empty(); ++k) {
    if (k == 3) g_capture_at = g_factorizations;
    mpc::step_point_mass(scene, tg.solve(scene).arms, tg.options().dt);
  }
  LSL_setMA27(&kkt::ma27::analyse, &kkt::ma27::factorize, &kkt::ma27::solve,
              &kkt::ma27::initialize);
  return g_captured.empty() ? CapturedKkt{} : g_captured.front();
}

struct OrderFigures {
  double order_us = 0.0, factor_us = 0.0;
  long lnz = 0;
  int negative = 0, zero = 0;
};

// Times an order (with the delays the solver derives from the values) and the numeric
// factorization in that order.
template <class Order>
OrderFigures order_figures(const CapturedKkt& m, Order&& order) {
  const int n = m.n, nz = m.nz;
  std::vector<char> delay(static_cast<std::size_t>(n), 1);
  std::vector<double> diag(static_cast<std::size_t>(n), 0.0);
  for (int k = 0; k < nz; ++k)
    if (m.irn[k] == m.icn[k]) diag[m.irn[k] - 1] += m.a[k];
  for (int i = 0; i < n; ++i) delay[i] = diag[i] == 0.0 ? 1 : 0;
  std::vector<int> perm(n), iperm(n);
  OrderFigures f;
  f.order_us = median_ns([&] { order(delay.data(), perm.data(), iperm.data()); }, 21, 5) * 1e-3;
  std::vector<int> ap(n + 1), ai(nz), map(nz), work(n), parent(n), counts(n), lp(n + 1), flag(n),
      stack(n), rp(n + 1);
  kkt::core::permuted_upper(n, m.irn.data(), m.icn.data(), nz, 1, iperm.data(), ap.data(),
                            ai.data(), map.data(), work.data());
  kkt::core::column_counts(n, ap.data(), ai.data(), parent.data(), counts.data(), lp.data(),
                           flag.data());
  f.lnz = lp[n];
  std::vector<int> li(lp[n]), ri(lp[n]), at(lp[n]);
  kkt::core::row_patterns(n, ap.data(), ai.data(), parent.data(), lp.data(), li.data(), rp.data(),
                          ri.data(), at.data(), flag.data(), stack.data(), counts.data());
  std::vector<double> ax(nz, 0.0), lx(lp[n]), d(n), y(n);
  for (int k = 0; k < nz; ++k)
    if (map[k] >= 0) ax[map[k]] += m.a[k];
  kkt::core::Inertia inertia;
  f.factor_us = median_ns(
                    [&] {
                      inertia = kkt::core::numeric(n, ap.data(), ai.data(), ax.data(), lp.data(),
                                                   li.data(), rp.data(), ri.data(), at.data(),
                                                   lx.data(), d.data(), y.data(), 1e-14);
                    },
                    51, 20) *
                1e-3;
  f.negative = inertia.negative;
  f.zero = inertia.zero;
  return f;
}

void compare_orderings(const Scenario& sc) {
  const CapturedKkt m = capture_kkt(sc);
  if (m.n == 0) return;
  const auto md = order_figures(m, [&](const char* delay, int* perm, int* iperm) {
    kkt::reference::minimum_degree(m.n, m.irn.data(), m.icn.data(), m.nz, 1, delay, perm, iperm);
  });
  std::vector<int> amd(m.n);
  const auto amd_figures = order_figures(m, [&](const char* delay, int* perm, int* iperm) {
    kkt::core::amd(m.n, m.irn.data(), m.icn.data(), m.nz, 1, amd.data());
    kkt::core::delay_zero_pivots(m.n, m.irn.data(), m.icn.data(), m.a.data(), m.nz, 1, delay,
                                 amd.data(), perm, iperm);
  });
  auto line = [](const char* name, const OrderFigures& f) {
    std::printf(
        "  %-34s order %8.1f us, nnz(L) %6ld, factorization %6.1f us (inertia -%d, %d "
        "zero)\n",
        name, f.order_us, f.lnz, f.factor_us, f.negative, f.zero);
  };
  std::printf("KKT ordering, %s: a matrix Ipopt factorized (n = %d, %d entries)\n", sc.name, m.n,
              m.nz);
  line("own minimum degree (former)", md);
  line("SuiteSparse AMD + delayed rows", amd_figures);
  std::printf("  AMD / own: order %.2fx, factorization %.2fx\n", amd_figures.order_us / md.order_us,
              amd_figures.factor_us / md.factor_us);
}

struct Args {
  std::string scenarios = "abc";
  int episodes = 40, steps = 25;
  std::vector<Config> configs;
  bool evaluation = true;
  bool kkt = true;
};

// "label:name=value,name=value" (label alone: the defaults under that name).
Config parse_config(const std::string& text) {
  Config c;
  const auto colon = text.find(':');
  c.label = text.substr(0, colon);
  if (colon == std::string::npos) return c;
  std::string rest = text.substr(colon + 1);
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    const std::string item = rest.substr(0, comma);
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      throw std::invalid_argument("--config: \"" + item + "\" is not name=value");
    c.options.emplace_back(item.substr(0, eq), item.substr(eq + 1));
    rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
  }
  return c;
}

void usage() {
  std::printf(
      "narrate_bench_mpc [--scenarios abc] [--episodes 40] [--steps 25] [--config "
      "LABEL[:NAME=VALUE,...]]...\n"
      "                  [--no-evaluation] [--no-kkt] [google-benchmark flags]\n"
      "  --config: solver settings to compare (Ipopt options, or linear_solver=ldl|mumps,\n"
      "            max_solve_time_s, cold_mu_init, warm_mu_init); with several, their\n"
      "            episodes are interleaved so machine load hits them alike.\n");
}

bool parse_args(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--scenarios")
      a.scenarios = value();
    else if (arg == "--episodes")
      a.episodes = std::stoi(value());
    else if (arg == "--steps")
      a.steps = std::stoi(value());
    else if (arg == "--config")
      a.configs.push_back(parse_config(value()));
    else if (arg == "--no-evaluation")
      a.evaluation = false;
    else if (arg == "--no-kkt")
      a.kkt = false;
    else if (arg == "--help" || arg == "-h") {
      usage();
      return false;
    } else if (arg.rfind("--benchmark", 0) != 0)
      throw std::invalid_argument("unknown argument " + arg);
  }
  if (a.configs.empty()) a.configs.push_back(Config{});
  return true;
}

void run_scenarios(const Args& args) {
  std::printf(
      "Trajectory Generator: N = 15, dt = 0.05 s, %d episodes x %d receding-horizon steps "
      "(each episode starts cold)\n",
      args.episodes, args.steps);
  for (const Scenario& sc : scenarios_all()) {
    if (args.scenarios.find(sc.key) == std::string::npos) continue;
    std::vector<mpc::TrajectoryGenerator> tgs;
    for (const Config& c : args.configs) tgs.emplace_back(options_of(c));
    std::vector<LoopStats> stats(args.configs.size());
    for (int e = 0; e < args.episodes; ++e)
      for (std::size_t c = 0; c < tgs.size(); ++c)
        run_episode(tgs[c], sc, static_cast<unsigned>(e + 1), args.steps, stats[c]);
    for (std::size_t c = 0; c < tgs.size(); ++c) print_loop(sc, args.configs[c], stats[c]);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  try {
    if (!parse_args(argc, argv, args)) return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "narrate_bench_mpc: %s\n", e.what());
    usage();
    return 2;
  }
  benchmark::Initialize(&argc, argv);
  run_scenarios(args);
  if (args.kkt)
    for (const Scenario& sc : scenarios_all())
      if (args.scenarios.find(sc.key) != std::string::npos) compare_orderings(sc);
  if (!args.evaluation) return 0;

  EvalFixture e;
  HandWritten hw(e);
  const double disagreement = check_agreement(e, hw);
  const double compiled = median_ns([&] { e.run_tapes(); });
  const double hand = median_ns([&] { hw.run(e); });
  std::printf(
      "evaluation of (a), 15 stages, values + Jacobian + Lagrangian Hessian: compiled "
      "%.0f ns, hand-written %.0f ns, ratio %.2f (target <= 2.00: %s; max relative "
      "difference %.1e)\n",
      compiled, hand, compiled / hand, compiled / hand <= 2.0 ? "met" : "NOT met", disagreement);
  std::printf("tape sizes: first order %zu instructions, second order %zu instructions\n",
              e.program.first_order()->num_instructions(),
              e.program.second_order()->num_instructions());
  std::fflush(stdout);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return disagreement < 1e-9 ? 0 : 1;
}
