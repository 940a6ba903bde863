// The Trajectory Tracker on the simulated arms (Bullet, not its own model): poses reached, a
// push rejected, a stale plan held, a second arm model driven by the same code; then the closed
// loop MPC -> tracker -> simulator on the shipped plans: a cube grasped, lifted and placed, a
// Stack episode, the two-arm pan lift keeping its handle distance, and a failing designer that
// leaves the arm holding.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include "narrate/core/error.hpp"
#include "narrate/dialect/formulation.hpp"
#include "narrate/episode/step.hpp"
#include "narrate/runner/episode_parts.hpp"
#include "narrate/runner/in_process.hpp"
#include "narrate/sim/world.hpp"
#include "narrate/tracker/trajectory_tracker.hpp"
#include "tracker/line_plan.hpp"

namespace narrate {
namespace {

using ::testing::HasSubstr;
using tracker::ReferencePlan;
using tracker::TrackerOutput;
using tracker::TrajectoryTracker;
using tracker::testing::line_plan;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string plan_path(const std::string& name) {
  return std::string(NARRATE_SOURCE_DIR) + "/prompts/plans/" + name + ".json";
}

// One simulated arm driven by a TrajectoryTracker built from the URDF the world loaded.
struct SimArm {
  sim::World world;
  std::string name = "arm";
  std::unique_ptr<TrajectoryTracker> tt;
  TrackerOutput out;

  explicit SimArm(const sim::RobotSpec& spec, const std::vector<double>& q0 = {}) {
    world.add_robot(name, spec, sim::Pose{}, q0);
    tracker::ChainSpec chain;
    chain.base_link = spec.description.links[spec.description.root_link].name;
    chain.tip_link = spec.tcp_link;
    tracker::TrackerConfig config;
    const sim::JointState js = world.joint_state(name);
    config.rest_posture = eigen(js.position);
    tt = std::make_unique<TrajectoryTracker>(
        tracker::RobotModel::from_urdf_file(spec.description.source, chain), config);
    tick();
  }
  static Eigen::VectorXd eigen(const std::vector<double>& v) {
    return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }
  // One controller update and one physics step.
  void tick() {
    const sim::JointState js = world.joint_state(name);
    out = tt->update(world.time(), eigen(js.position), eigen(js.velocity));
    ASSERT_TRUE(out.torque.allFinite());
    const sim::CommandStatus st = world.set_joint_torques(
        name,
        std::span<const double>(out.torque.data(), static_cast<std::size_t>(out.torque.size())));
    ASSERT_TRUE(st.accepted) << st.message;
    world.step();
  }
  Vec3 tcp() const { return world.tcp_pose(name).position; }
};

// Drives the arm through the targets, replanning every 50 ms as the MPC does; returns the RMS
// tracking error and checks each target is reached within 5 mm.
double reach(SimArm& arm, const std::vector<std::pair<Vec3, double>>& targets,
             double seconds = 3.0) {
  double sq = 0.0;
  int n = 0;
  for (const auto& [target, yaw] : targets) {
    Vec3 planned = arm.out.position;
    double planned_yaw = arm.out.yaw;
    for (int replan = 0; replan < static_cast<int>(seconds / 0.05); ++replan) {
      const ReferencePlan plan =
          line_plan(arm.world.time(), planned, planned_yaw, target, yaw, 0.2);
      EXPECT_EQ(arm.tt->set_plan(plan), "");
      for (int k = 0; k < 50; ++k) {
        arm.tick();
        EXPECT_FALSE(arm.out.holding) << arm.out.reason;
        sq += (arm.out.position - arm.out.reference_position).squaredNorm();
        ++n;
      }
      planned = tracker::sample(plan, arm.world.time()).position;
      planned_yaw = tracker::sample(plan, arm.world.time()).yaw;
    }
    EXPECT_LT((arm.tcp() - target).norm(), 0.005) << "target " << target.transpose();
    EXPECT_NEAR(arm.out.yaw, yaw, 0.03) << "target " << target.transpose();
  }
  return std::sqrt(sq / std::max(n, 1));
}

// ---- the tracker on the simulated Panda --------------------------------------------------------

TEST(TrackerInSimulator, PandaReachesPosesWithinFiveMillimetres) {
  SimArm arm(sim::panda_spec());
  const double rms = reach(arm, {{{0.45, 0.0, 0.30}, 0.0},
                                 {{0.50, 0.15, 0.15}, 0.4},
                                 {{0.40, -0.2, 0.10}, -0.5},
                                 {{0.55, 0.05, 0.25}, 0.2}});
  EXPECT_LT(rms, 0.005) << "RMS tracking error";
}

TEST(TrackerInSimulator, PandaHoldsItsPoseUnderAPush) {
  SimArm arm(sim::panda_spec());
  for (int k = 0; k < 300; ++k) arm.tick();  // no plan: it holds where it is
  EXPECT_TRUE(arm.out.holding);
  const Vec3 start = arm.tcp();
  double worst = 0.0;
  arm.world.set_external_force(arm.name, "panda_hand", Vec3(0.0, 20.0, -10.0));
  for (int k = 0; k < 200; ++k) {
    arm.tick();
    worst = std::max(worst, (arm.tcp() - start).norm());
  }
  EXPECT_GT(worst, 1e-4);  // the push did act
  EXPECT_THROW(arm.world.set_external_force(arm.name, "panda_handle", Vec3::Zero()), InputError);
  EXPECT_THROW(arm.world.set_external_force(arm.name, "panda_hand", Vec3(NAN, 0, 0)), InputError);
  arm.world.set_external_force(arm.name, "panda_hand", Vec3::Zero());
  for (int k = 0; k < 1500; ++k) {
    arm.tick();
    worst = std::max(worst, (arm.tcp() - start).norm());
  }
  EXPECT_LT(worst, 0.03);                        // compliant but bounded
  EXPECT_LT((arm.tcp() - start).norm(), 0.003);  // and back
}

TEST(TrackerInSimulator, AStalePlanMakesTheArmHold) {
  SimArm arm(sim::panda_spec());
  const Vec3 start = arm.tcp();
  ASSERT_EQ(arm.tt->set_plan(line_plan(arm.world.time(), start, arm.out.yaw,
                                       start + Vec3(0.0, 0.3, 0.0), arm.out.yaw, 0.2)),
            "");
  for (int k = 0; k < 1200; ++k) arm.tick();  // never renewed
  EXPECT_TRUE(arm.out.holding);
  EXPECT_THAT(arm.out.reason, HasSubstr("stale"));
  const Vec3 held = arm.tcp();
  EXPECT_LT((held - start).norm(), 0.2 * 0.25 + 0.02);  // stopped about when the plan went stale
  for (int k = 0; k < 1000; ++k) arm.tick();
  EXPECT_LT((arm.tcp() - held).norm(), 0.005);
}

TEST(TrackerInSimulator, ASecondArmModelReachesTargetsWithTheSameCode) {
  // The UR5e: six joints, no gripper, another URDF; its flange pointing down.
  const sim::RobotSpec spec = sim::generic_spec(sim::load_urdf(sim::robots_dir() + "/ur5e.urdf"));
  SimArm arm(spec, {0.2, -1.2, 1.4, -1.77, -1.57, 0.3});
  const Vec3 p0 = arm.tcp();
  const double yaw0 = arm.out.yaw;
  const double rms = reach(arm, {{p0 + Vec3(0.0, 0.0, 0.0), yaw0},
                                 {p0 + Vec3(0.08, 0.05, -0.05), yaw0 + 0.3},
                                 {p0 + Vec3(-0.05, -0.08, 0.05), yaw0 - 0.2}});
  EXPECT_LT(rms, 0.005) << "RMS tracking error";
}

// ---- plan files --------------------------------------------------------------------------------

TEST(PlanFile, ShippedPlansParseForTheirTasks) {
  for (const char* name : {"stack", "pyramid", "l"}) {
    const auto steps = episode::parse_plan_file(read_file(plan_path(name)), {""}, name);
    EXPECT_GT(steps.size(), 10u) << name;
    for (const auto& s : steps) EXPECT_EQ(s.task.gripper, !s.od.has_value()) << s.task.text;
  }
  const auto steak =
      episode::parse_plan_file(read_file(plan_path("steak_lift")), {"left", "right"});
  EXPECT_TRUE(steak.at(0).task.gripper);
}

TEST(PlanFile, BadPlansNameTheTaskAndTheProblem) {
  const auto error = [](const std::string& text) {
    try {
      episode::parse_plan_file(text, {""}, "p.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error("{"), HasSubstr("p.json: not valid JSON"));
  EXPECT_THAT(error(R"j({"steps": []})j"), HasSubstr("expected {\"tasks\""));
  EXPECT_THAT(error(R"j({"tasks": []})j"), HasSubstr("no task"));
  EXPECT_THAT(error(R"j({"tasks": [{"text": "move up"}]})j"),
              HasSubstr("tasks[0]: the motion \"move up\" needs its \"od\""));
  EXPECT_THAT(error(R"j({"tasks": [{"text": "close_gripper()", "od": {}}]})j"),
              HasSubstr("tasks[0]: a gripper action takes no \"od\""));
  EXPECT_THAT(error(R"j({"tasks": [{"text": "open_gripper()"}, {"text": "up", "odd": 1}]})j"),
              HasSubstr("tasks[1]: unknown key \"odd\""));
  EXPECT_THAT(error(R"j({"tasks": [{"text": "up", "od": {"objective": "ca.sumsqr(x"}}]})j"),
              HasSubstr("tasks[0].od"));
}

// ---- the closed loop in the simulator ----------------------------------------------------------

runner::RunOptions plan_run(const std::string& task, const std::string& plan, unsigned seed) {
  runner::RunOptions o;
  o.task = task;
  o.seed = seed;
  o.plan = episode::parse_plan_file(read_file(plan_path(plan)), runner::task_arms(task), plan);
  return o;
}

TEST(SimulatedEpisode, TheWallClockStartsAtTickZeroNotWhileSettingUp) {
  // The real-time factor and --real-time pacing count from tick 0: a simulator participant
  // that set up and waited for its DDS peers must neither report that time nor rush to catch up
  // after it.
  using Clock = std::chrono::steady_clock;
  const auto seconds = [](Clock::duration d) { return std::chrono::duration<double>(d).count(); };
  runner::RunOptions o;
  o.task = "stack";
  runner::SimulatedEpisode sim(o);
  // What a verdict takes (the episode reads the wall clock as it starts one).
  const auto v0 = Clock::now();
  (void)sim.result(false, false);
  const double verdict = seconds(Clock::now() - v0);
  // Setting up after the world is built, as a participant does before tick 0: the arms' models
  // from the URDF, and worlds from the scene description until that took well over a verdict.
  const auto setup0 = Clock::now();
  const auto arms = runner::episode_arms(sim.scene());
  for (int i = 0; i < 50 && seconds(Clock::now() - setup0) < 3.0 * verdict + 0.005; ++i)
    const runner::SimulatedEpisode other(o);
  const auto t0 = Clock::now();
  sim.start_clock();
  sim.hold_arms();
  for (int i = 0; i < 100; ++i) sim.step();  // 0.1 s of sim time, a few ms of wall time
  const double rtf = sim.result(false, false).real_time_factor;
  const double stepping = seconds(Clock::now() - t0), setup = seconds(t0 - setup0);
  ASSERT_EQ(arms.size(), 1u);
  ASSERT_GT(rtf, 0.0);
  const double counted = sim.time() / rtf;  // the wall time the episode counted
  EXPECT_LE(counted, stepping) << "the wall clock counts from start_clock() only";
  // The premise: a clock that counted the set-up too would be past that bound.
  ASSERT_GT(counted + setup, stepping)
      << "setting up " << setup << " s, stepping " << stepping << " s, counted " << counted << " s";
}

TEST(ClosedLoop, GraspsLiftsAndPlacesACube) {
  runner::RunOptions o = plan_run("stack", "stack", 4);
  o.plan.resize(9);  // the red cube onto the blue one, gripper up
  double red_z0 = -1.0, red_z_max = -1.0;
  bool held = false;
  o.observe = [&](const sim::Snapshot& s) {
    const double z = s.object("red_cube")->pose.position.z();
    if (red_z0 < 0.0) red_z0 = z;
    red_z_max = std::max(red_z_max, z);
    // Closed on the cube: the fingers stop at its width, short of the commanded width.
    const auto& g = s.grippers.at(0);
    if (g.target_width < 0.01 && g.width > 0.03) held = true;
  };
  const runner::RunResult r = runner::run_episode(o);
  EXPECT_TRUE(held) << "the gripper never closed on the cube";
  EXPECT_GT(red_z_max - red_z0, 0.08) << "the cube was not lifted";
  EXPECT_FALSE(r.collision);
  EXPECT_FALSE(r.code_failure);
  EXPECT_EQ(r.steps_done, 9);
  const auto& red = r.final_objects.at("red_cube");
  const auto& blue = r.final_objects.at("blue_cube");
  EXPECT_LT(std::hypot(red[0] - blue[0], red[1] - blue[1]), 0.015);
  EXPECT_NEAR(red[2] - blue[2], 0.04, 0.008);  // resting on it (4 cm cubes)
}

TEST(ClosedLoop, EveryFormulationIsCompiledOnceOnItsWayToTheTrajectoryGenerator) {
  // The plan file's designer compiles each answer; the executive and the planning stage take
  // the compiled formulation as it is.
  runner::RunOptions o = plan_run("stack", "stack", 4);
  o.plan.resize(9);  // the red cube onto the blue one, gripper up
  int formulations = 0;
  o.progress = [&](const std::string& l) {
    formulations += l.find(" formulation: ") != std::string::npos ? 1 : 0;
  };
  const std::uint64_t before = dialect::compile_count();
  const runner::RunResult r = runner::run_episode(o);
  ASSERT_EQ(r.steps_done, 9) << ::testing::PrintToString(r.reasons);
  ASSERT_GE(formulations, 5);  // the premise: several motions, each formulated once
  EXPECT_EQ(dialect::compile_count() - before, static_cast<std::uint64_t>(formulations));
}

TEST(ClosedLoop, TheShippedStackPlanSucceeds) {
  const runner::RunResult r = runner::run_episode(plan_run("stack", "stack", 7));
  EXPECT_TRUE(r.success) << ::testing::PrintToString(r.reasons);
  EXPECT_FALSE(r.collision);
  EXPECT_GT(r.ee_distance_m, 1.0);
  EXPECT_LT(r.statistics.tracking_rms(), 0.005);
}

TEST(ClosedLoop, TheTwoArmPanLiftKeepsTheHandleDistance) {
  runner::RunOptions o = plan_run("steak", "steak_lift", 1);
  double d0 = -1.0, worst = 0.0, pan_z0 = -1.0, pan_z_max = -1.0;
  o.observe = [&](const sim::Snapshot& s) {
    const double z = s.object("pan")->pose.position.z();
    if (pan_z0 < 0.0) pan_z0 = z;
    pan_z_max = std::max(pan_z_max, z);
    const auto& l = s.grippers.at(0);
    const auto& r = s.grippers.at(1);
    if (l.target_width > 0.01 || r.target_width > 0.01) return;  // not both closed
    if (z - pan_z0 < 0.005) return;  // measured while the pan is off the stove
    const double d = (l.tcp.position - r.tcp.position).norm();
    if (d0 < 0.0) d0 = d;
    worst = std::max(worst, std::abs(d - d0));
  };
  o.time_limit = 25.0;
  const runner::RunResult r = runner::run_episode(o);
  EXPECT_FALSE(r.code_failure);
  EXPECT_GT(pan_z_max - pan_z0, 0.05) << "the pan was not lifted";
  ASSERT_GT(d0, 0.0);
  EXPECT_LT(worst, 0.01) << "handle distance changed by " << worst << " m";
}

// An Optimization Designer whose every answer is unusable.
class FailingDesigner : public episode::Designer {
 public:
  episode::Formulated design(const episode::StepContext&) override {
    throw InputError("objective: unknown name 'x_lft' (did you mean 'x'?)");
  }
  episode::Formulated revise(const episode::StepContext& c, const std::string&) override {
    return design(c);
  }
  episode::Formulated feedback(const episode::StepContext& c, const std::string&) override {
    return design(c);
  }
  std::string describe() const override { return "failing"; }
};

TEST(ClosedLoop, AFailingDesignerIsACodeFailureAndTheArmHolds) {
  runner::RunOptions o = plan_run("stack", "stack", 2);
  o.designer = std::make_shared<FailingDesigner>();
  o.time_limit = 3.0;
  Vec3 first = Vec3::Constant(-1.0);
  double moved = 0.0;
  o.observe = [&](const sim::Snapshot& s) {
    const Vec3 p = s.grippers.at(0).tcp.position;
    if (first.x() == -1.0) first = p;
    moved = std::max(moved, (p - first).norm());
  };
  const runner::RunResult r = runner::run_episode(o);
  EXPECT_TRUE(r.code_failure);
  EXPECT_FALSE(r.success);
  EXPECT_LT(moved, 0.005);
  EXPECT_THAT(::testing::PrintToString(r.reasons), HasSubstr("code failure"));
}

}  // namespace
}  // namespace narrate
