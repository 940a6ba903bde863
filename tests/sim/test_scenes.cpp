// Task scenes: names, layout, seeds (jitter, no overlaps, determinism), reachability, stability.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>

#include "helpers.hpp"
#include "narrate/core/error.hpp"
#include "narrate/core/scene.hpp"
#include "narrate/sim/scenes.hpp"

namespace narrate::sim {
namespace {

using ::testing::HasSubstr;

const std::vector<Task> kTasks = {Task::Stack, Task::Pyramid, Task::L,
                                  Task::Clean, Task::MoveWet, Task::CookSteak};

std::vector<std::string> movable_names(const SceneSpec& s) {
  std::vector<std::string> out;
  for (const auto& o : s.objects)
    if (!o.fixed()) out.push_back(o.name);
  return out;
}

TEST(Tasks, NamesRoundTripAndUnknownOnesListTheValidOnes) {
  for (Task t : kTasks) EXPECT_EQ(parse_task(task_name(t)), t);
  EXPECT_EQ(parse_task("Move-Wet"), Task::MoveWet);
  EXPECT_EQ(parse_task("L"), Task::L);
  try {
    parse_task("stak");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown task 'stak'"));
    for (const auto& n : task_names()) EXPECT_THAT(e.what(), HasSubstr(n));
  }
}

TEST(Scenes, HoldTheObjectsOfEachTask) {
  using ::testing::UnorderedElementsAre;
  EXPECT_THAT(movable_names(make_scene(Task::Stack, 0)),
              UnorderedElementsAre("blue_cube", "red_cube", "green_cube", "orange_cube"));
  EXPECT_THAT(movable_names(make_scene(Task::Clean, 0)), UnorderedElementsAre("sponge", "pan"));
  EXPECT_THAT(movable_names(make_scene(Task::MoveWet, 0)), UnorderedElementsAre("sponge", "pan"));
  EXPECT_THAT(movable_names(make_scene(Task::CookSteak, 0)), UnorderedElementsAre("pan", "steak"));
  EXPECT_NE(make_scene(Task::MoveWet, 0).object("sink"), nullptr);
  EXPECT_NE(make_scene(Task::CookSteak, 0).object("stove"), nullptr);
  for (Task t : kTasks) {
    const SceneSpec s = make_scene(t, 0);
    EXPECT_NE(s.object("table"), nullptr);
    EXPECT_EQ(s.robots.size(), is_dual_arm(t) ? 2u : 1u);
    EXPECT_EQ(s.query, default_query(t));
    EXPECT_NO_THROW(s.camera("viewer"));
  }
  const SceneSpec dual = make_scene(Task::CookSteak, 0);
  EXPECT_EQ(dual.robots[0].name, "left");
  EXPECT_GT(dual.robots[0].base.position.y(), 0.0);
  EXPECT_EQ(dual.robots[1].name, "right");
  EXPECT_LT(dual.robots[1].base.position.y(), 0.0);
  // The pan of Cook Steak has two handles.
  int handles = 0;
  for (const auto& f : dual.object("pan")->frames) handles += f.name.rfind("handle", 0) == 0;
  EXPECT_EQ(handles, 2);
}

TEST(Scenes, CubesAreFourCentimetresWithDistinctColoursAndMarkers) {
  const SceneSpec s = make_scene(Task::L, 4);
  std::set<int> markers;
  std::set<std::tuple<double, double, double>> colours;
  for (const auto& c : {"blue_cube", "red_cube", "green_cube", "orange_cube"}) {
    const ObjectSpec* o = s.object(c);
    ASSERT_NE(o, nullptr);
    ASSERT_EQ(o->parts.size(), 1u);
    EXPECT_EQ(o->parts[0].shape.size, Vec3::Constant(0.04));
    EXPECT_DOUBLE_EQ(o->size, 0.04);
    markers.insert(o->parts[0].appearance.marker_id);
    const Rgba& col = o->parts[0].appearance.colour;
    colours.insert({col.r, col.g, col.b});
  }
  EXPECT_EQ(markers.size(), 4u);
  EXPECT_EQ(colours.size(), 4u);
  EXPECT_EQ(markers.count(-1), 0u);
}

TEST(Scenes, SeedsJitterPlacementsByAFewCentimetresWithoutOverlap) {
  for (Task t : kTasks) {
    const SceneSpec a = make_scene(t, 11), a2 = make_scene(t, 11), b = make_scene(t, 12);
    double largest = 0.0;
    bool any_moved = false;
    for (const auto& name : movable_names(a)) {
      const Pose pa = a.object(name)->pose, pa2 = a2.object(name)->pose, pb = b.object(name)->pose;
      EXPECT_EQ(pa.position, pa2.position) << name;  // same seed, same scene, bit for bit
      EXPECT_EQ(pa.orientation.coeffs(), pa2.orientation.coeffs());
      const double d = (pa.position - pb.position).head<2>().norm();
      largest = std::max(largest, d);
      any_moved |= d > 1e-4;
    }
    EXPECT_TRUE(any_moved) << task_name(t);
    EXPECT_LT(largest, 0.09) << task_name(t);  // a few cm each way
    // No overlaps: after a second of physics nothing has been pushed apart.
    World w = build_world(a);
    for (const auto& r : w.robot_names()) w.hold(r);
    w.step(1000);
    for (const auto& name : movable_names(a)) {
      const double moved = (w.object_pose(name).position - a.object(name)->pose.position).norm();
      EXPECT_LT(moved, 0.002) << task_name(t) << " " << name;
    }
  }
}

TEST(Scenes, CubesNeverOverlapOverManySeeds) {
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const SceneSpec s = make_scene(Task::Stack, seed);
    const auto names = movable_names(s);
    for (std::size_t i = 0; i < names.size(); ++i)
      for (std::size_t j = i + 1; j < names.size(); ++j) {
        const double d = (s.object(names[i])->pose.position - s.object(names[j])->pose.position)
                             .head<2>()
                             .norm();
        EXPECT_GT(d, 0.04 * std::sqrt(2.0)) << "seed " << seed;
      }
  }
}

TEST(Scenes, EveryArmReachesWhatItsTaskNeedsWithTheGripperDown) {
  using testing::down;
  for (Task t : kTasks) {
    const SceneSpec s = make_scene(t, 2);
    World w = build_world(s);
    std::vector<std::pair<std::string, Vec3>> needs;  // robot, TCP position
    auto frame = [&](const std::string& o, const std::string& f, const Pose& object_pose) {
      for (const auto& fr : s.object(o)->frames)
        if (fr.name == f) return (object_pose * fr.pose).position;
      ADD_FAILURE() << o << " has no frame " << f;
      return Vec3(Vec3::Zero());
    };
    const Vec3 up(0, 0, 0.05);
    switch (t) {
      case Task::Stack:
      case Task::Pyramid:
      case Task::L:
        for (const auto& c : movable_names(s))
          needs.emplace_back("panda", s.object(c)->pose.position + up);
        break;
      case Task::Clean:
        needs.emplace_back("panda", s.object("sponge")->pose.position + up);
        needs.emplace_back("panda", s.object("pan")->pose.position + up);
        needs.emplace_back("panda", frame("pan", "handle", s.object("pan")->pose) + up);
        break;
      case Task::MoveWet: {
        const Pose sink = s.object("sink")->pose;
        needs.emplace_back("left", s.object("sponge")->pose.position + up);
        needs.emplace_back("left", sink.position + Vec3(0, 0, 0.1));
        needs.emplace_back("right", frame("pan", "handle", s.object("pan")->pose) + up);
        // The pan carried under the sponge to the sink.
        Pose there = s.object("pan")->pose;
        there.position = sink.position + Vec3(0, 0, 0.05);
        needs.emplace_back("right", frame("pan", "handle", there) + up);
        break;
      }
      case Task::CookSteak: {
        const Pose burner = s.object("stove")->pose * s.object("stove")->frames[0].pose;
        Pose on = s.object("pan")->pose;
        on.position = burner.position;
        for (const auto& [r, h] :
             {std::pair{"left", "handle_left"}, std::pair{"right", "handle_right"}}) {
          needs.emplace_back(r, frame("pan", h, s.object("pan")->pose) + up);
          needs.emplace_back(r, frame("pan", h, on) + up);
        }
        needs.emplace_back("right", s.object("steak")->pose.position + up);
        needs.emplace_back("right", burner.position + Vec3(0, 0, 0.1));
        break;
      }
    }
    for (const auto& [r, p] : needs) {
      const auto q = testing::solve_ik(w, r, Pose{p, down(0.0)}, w.joint_state(r).position);
      EXPECT_TRUE(q.has_value()) << task_name(t) << ": " << r << " cannot reach " << p.transpose();
    }
  }
}

TEST(Scenes, SceneStateIsValidForThePlanner) {
  for (Task t : kTasks) {
    World w = build_world(make_scene(t, 1));
    const SceneState s = w.scene_state();
    EXPECT_NO_THROW(validate_scene(s)) << task_name(t);
    EXPECT_EQ(s.arms.size(), is_dual_arm(t) ? 2u : 1u);
    if (!is_dual_arm(t)) {
      EXPECT_EQ(s.arms[0].name, "");
      EXPECT_NEAR(s.arms[0].psi, 0.0, 1e-6);  // the ready posture
    }
  }
  const SceneState cook = build_world(make_scene(Task::CookSteak, 1)).scene_state();
  EXPECT_NE(cook.object("pan_handle_left"), nullptr);
  EXPECT_NE(cook.object("stove_burner"), nullptr);
  EXPECT_NE(cook.arm("left"), nullptr);
}

TEST(Scenes, UnknownCameraListsTheCameras) {
  const SceneSpec s = make_scene(Task::Stack, 0);
  try {
    s.camera("ceiling");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("viewer"));
    EXPECT_THAT(e.what(), HasSubstr("top"));
  }
}

TEST(Determinism, SameSeedAndCommandsGiveTheSameEpisodeBitForBit) {
  // The arm sweeps through the cubes; contacts, sleeping and waking all take part.
  auto run = [](std::uint64_t seed) {
    World w = build_world(make_scene(Task::Stack, seed));
    const testing::JointPd pd = testing::JointPd::panda();
    const Pose c = w.object_pose("green_cube");
    testing::move_tcp(w, "panda", Pose{c.position + Vec3(-0.1, 0.0, 0.03), testing::down(0.3)}, 1.0,
                      pd, 0.0);
    testing::move_tcp(w, "panda", Pose{c.position + Vec3(0.1, 0.05, 0.03), testing::down(0.3)}, 0.8,
                      pd, 0.5);
    std::vector<double> out;
    for (const auto& n : w.object_names()) {
      const Pose p = w.object_pose(n);
      out.insert(out.end(), {p.position.x(), p.position.y(), p.position.z(), p.orientation.w()});
    }
    for (double q : w.joint_state("panda").position) out.push_back(q);
    return out;
  };
  const auto a = run(5), b = run(5), c = run(6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

}  // namespace
}  // namespace narrate::sim
