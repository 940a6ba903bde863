// The 1 kHz path allocates nothing. This binary replaces malloc/calloc/realloc/free and the
// global operator new/delete with counting versions (Eigen allocates through malloc, the
// standard library through operator new); the tests count what the tracker, the gripper
// monitor and the episode's tracking stage allocate and free while they run many ticks, on
// every path: tracking, no plan, a hold, a stale plan, an invalid joint state, a singular pose.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include "common/panda_model.hpp"
#include "narrate/episode/stages.hpp"
#include "narrate/sim/robot_description.hpp"
#include "narrate/tracker/arm_plant.hpp"
#include "narrate/tracker/gripper.hpp"
#include "narrate/tracker/trajectory_tracker.hpp"
#include "tracker/line_plan.hpp"
#include "tracker/reference_controller.hpp"

// ---- the counting allocator --------------------------------------------------------------------

namespace {

thread_local bool t_counting = false;  // counts only on the thread that armed it
thread_local long t_calls = 0;

void count() {
  if (t_counting) ++t_calls;
}

}  // namespace

// glibc's own entry points, so that the replacements below do not call themselves.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);

void* malloc(std::size_t size) noexcept {
  count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  count();
  return __libc_realloc(p, size);
}
void free(void* p) noexcept {
  if (p) count();
  __libc_free(p);
}
}

namespace {

void* allocate(std::size_t size, std::size_t alignment = 0) {
  count();
  void* p =
      alignment ? __libc_memalign(alignment, size ? size : 1) : __libc_malloc(size ? size : 1);
  if (!p) throw std::bad_alloc();
  return p;
}

void release(void* p) noexcept {
  if (p) count();
  __libc_free(p);
}

}  // namespace

void* operator new(std::size_t size) { return allocate(size); }
void* operator new[](std::size_t size) { return allocate(size); }
void* operator new(std::size_t size, std::align_val_t a) {
  return allocate(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a) {
  return allocate(size, static_cast<std::size_t>(a));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  count();
  return __libc_malloc(size ? size : 1);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  count();
  return __libc_malloc(size ? size : 1);
}
void operator delete(void* p) noexcept { release(p); }
void operator delete[](void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t) noexcept { release(p); }
void operator delete(void* p, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::align_val_t) noexcept { release(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { release(p); }

namespace narrate::tracker {
namespace {

using ::testing::HasSubstr;
using testing::line_plan;

/// Heap calls (allocations and frees) made by `body` on this thread.
template <class Body>
long heap_calls(Body&& body) {
  t_calls = 0;
  t_counting = true;
  body();
  t_counting = false;
  return t_calls;
}

RobotModel panda() { return narrate::testing::panda_model(); }
Eigen::VectorXd home() { return narrate::testing::panda_ready(); }

TEST(CountingAllocator, SeesEigenTheStandardLibraryAndFrees) {
  // The premise of every test below: an allocation of either kind, and its free, is counted.
  EXPECT_EQ(heap_calls([] { Eigen::VectorXd v = Eigen::VectorXd::Zero(7); }), 2);
  EXPECT_EQ(heap_calls([] { std::vector<double> v(7); }), 2);
  EXPECT_EQ(heap_calls([] { std::string s(40, 'x'); }), 2);
  EXPECT_EQ(heap_calls([] {}), 0);
}

// The arm's motion between ticks: the model's forward dynamics (which allocates; not counted).
struct Plant {
  const RobotModel& model;
  Eigen::VectorXd q, qd;
  void step(const Eigen::VectorXd& tau) {
    qd += 0.001 * model.forward_dynamics(q, qd, tau);
    q += 0.001 * qd;
  }
};

// Runs `ticks` updates from time t on, counting only the updates' heap calls.
long run_ticks(TrajectoryTracker& tt, Plant& plant, double& t, int ticks) {
  long calls = 0;
  for (int k = 0; k < ticks; ++k) {
    const TrackerOutput* out = nullptr;
    calls += heap_calls([&] { out = &tt.update(t, plant.q, plant.qd); });
    plant.step(out->torque);
    t += 0.001;
  }
  return calls;
}

TEST(TrackerRealTime, UpdateAllocatesNothingOnAnyPath) {
  const RobotModel m = panda();
  TrajectoryTracker tt(m);
  Plant plant{m, home(), Eigen::VectorXd::Zero(7)};
  double t = 0.0;

  // No plan yet (the first tick also computes the start-up gravity torque).
  EXPECT_EQ(run_ticks(tt, plant, t, 200), 0) << "no plan";
  EXPECT_TRUE(tt.update(t, plant.q, plant.qd).holding);

  // Tracking plans renewed every 50 ms (set_plan may allocate: it runs at the MPC's rate).
  const Vec3 start = tt.update(t, plant.q, plant.qd).position;
  long tracking = 0;
  for (int replan = 0; replan < 10; ++replan) {
    ASSERT_EQ(tt.set_plan(line_plan(t, start, 0.0, start + Vec3(0.1, 0.05, -0.05), 0.2, 0.2)), "");
    tracking += run_ticks(tt, plant, t, 50);
    ASSERT_FALSE(tt.update(t, plant.q, plant.qd).holding);
  }
  EXPECT_EQ(tracking, 0) << "tracking";

  // The plan is not renewed: after 0.25 s the tracker holds on its own.
  EXPECT_EQ(run_ticks(tt, plant, t, 400), 0) << "stale plan";
  EXPECT_THAT(tt.update(t, plant.q, plant.qd).reason, HasSubstr("stale plan"));

  // A hold asked for from outside, then ticks.
  EXPECT_EQ(heap_calls([&] { tt.hold("MPC: solver failed"); }), 0);
  EXPECT_EQ(run_ticks(tt, plant, t, 100), 0) << "hold";
  EXPECT_EQ(tt.update(t, plant.q, plant.qd).reason, "MPC: solver failed");

  // Invalid joint states: a NaN and a wrong size.
  Eigen::VectorXd nan_q = plant.q;
  nan_q[2] = std::nan("");
  const Eigen::VectorXd short_q = Eigen::VectorXd::Zero(3);
  long invalid = 0;
  for (int k = 0; k < 20; ++k) {
    invalid += heap_calls([&] { tt.update(t, k % 2 ? nan_q : short_q, plant.qd); });
    t += 0.001;
  }
  EXPECT_EQ(invalid, 0) << "invalid joint state";
  EXPECT_THAT(tt.update(t, nan_q, plant.qd).reason, HasSubstr("invalid joint state"));
}

TEST(TrackerRealTime, AnArmWithoutRedundancyTracksWithoutAllocating) {
  // The UR5e: six joints, so the null space the Panda's seventh joint gives is empty.
  const sim::RobotSpec ur = sim::robot_spec("ur5e");
  ChainSpec chain;
  chain.base_link = ur.description.links[ur.description.root_link].name;
  chain.tip_link = ur.tcp_link;
  const RobotModel m = RobotModel::from_urdf(ur.urdf, chain, "ur5e URDF");
  ASSERT_EQ(m.dof(), 6) << "the premise: no redundancy";
  const Eigen::VectorXd q0 = Eigen::Map<const Eigen::VectorXd>(ur.home.data(), 6);
  TrajectoryTracker tt(m);
  Plant plant{m, q0, Eigen::VectorXd::Zero(6)};
  double t = 0.0;
  EXPECT_EQ(run_ticks(tt, plant, t, 100), 0) << "no plan";
  const Vec3 start = tt.update(t, plant.q, plant.qd).position;
  long tracking = 0;
  for (int replan = 0; replan < 10; ++replan) {
    ASSERT_EQ(tt.set_plan(line_plan(t, start, 0.0, start + Vec3(0.08, 0.05, -0.05), 0.2, 0.2)), "");
    tracking += run_ticks(tt, plant, t, 50);
    ASSERT_FALSE(tt.update(t, plant.q, plant.qd).holding);
  }
  EXPECT_EQ(tracking, 0) << "tracking";
}

TEST(TrackerRealTime, TheMockRobotsArmPlantStepsWithoutAllocating) {
  const RobotModel m = panda();
  ArmPlant plant(m, home());
  JointVector tau = JointVector::Zero(7), held = plant.q();
  EXPECT_EQ(heap_calls([&] {
              for (int k = 0; k < 100; ++k) {
                plant.holding_torque(held, tau);
                plant.step(tau, 0.001);
              }
            }),
            0);
}

TEST(TrackerRealTime, SingularPoseAllocatesNothing) {
  const RobotModel m = panda();
  TrajectoryTracker tt(m);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);  // stretched straight up
  q[3] = -0.003;
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(7);
  // Premise: here Lambda^-1 has an eigenvalue below the floor, so the damped inverse is used.
  ASSERT_LT(testing::smallest_lambda_inverse_eigenvalue(m, q), tt.config().singular_value_floor);
  tt.update(0.0, q, qd);
  ASSERT_EQ(tt.set_plan(line_plan(0.0, {0.6, 0.3, 0.1}, 1.0, {0.6, 0.3, 0.1}, 1.0, 0.2)), "");
  long calls = 0;
  for (int k = 1; k < 100; ++k) calls += heap_calls([&] { tt.update(0.001 * k, q, qd); });
  EXPECT_EQ(calls, 0);
  EXPECT_FALSE(tt.update(0.1, q, qd).holding);
}

TEST(TrackerRealTime, GripperMonitorAllocatesNothing) {
  GripperMonitor g;
  g.command(GripperAction::Close);
  double w = 0.08;
  const long calls = heap_calls([&] {
    for (int k = 0; k < 600; ++k) {
      w = std::max(0.04, w - 0.1 * 0.001);
      g.update(0.001 * k, w);
    }
  });
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(g.state(), GraspState::Holding);  // it did detect the grasp on the way
}

TEST(TrackerRealTime, TrackingStageUpdateAllocatesNothing) {
  const RobotModel m = panda();
  episode::ArmSetup setup{"", m, {}, {}, {}};
  episode::TrackingStage stage({setup});
  std::vector<episode::ArmInput> in(1);
  in[0].q = home();
  in[0].qd = Eigen::VectorXd::Zero(7);
  const Vec3 x = m.forward(home()).translation();

  // An MPC tick with a motion step and a gripper command (apply may allocate: 20 Hz).
  episode::Decision decision;
  decision.solve = true;
  decision.arms.resize(1);
  decision.arms[0].gripper = GripperCommand{0.08, 40.0};
  SceneState scene;
  scene.arms.resize(1);
  scene.arms[0].position = x;
  mpc::MpcSolution solution;
  solution.hold = false;
  solution.arms.resize(1);
  for (int k = 1; k <= 15; ++k) {
    solution.arms[0].positions.push_back(x + Vec3(0.002 * k, 0, 0));
    solution.arms[0].yaws.push_back(0.0);
  }
  stage.apply(0.0, decision, scene, &solution, 0.05);

  bool gripper_sent = false, non_finite = false;
  const long calls = heap_calls([&] {
    for (int k = 0; k < 50; ++k) {
      const std::vector<episode::ArmOutput>& out = stage.update(0.001 * k, in);
      gripper_sent |= out[0].gripper.has_value();
      non_finite |= !out[0].torque.allFinite();
    }
  });
  EXPECT_EQ(calls, 0);
  EXPECT_TRUE(gripper_sent);  // the pending gripper command went out on the way
  EXPECT_FALSE(non_finite);
  EXPECT_GT(stage.statistics().tracking_samples, 0);  // and the motion step was tracked
}

}  // namespace
}  // namespace narrate::tracker
