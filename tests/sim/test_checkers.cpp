// Judges: static cube states built by hand (both verdicts), queries, episodes fed synthetic
// snapshots (clean, move wet, cook steak), and real episodes in the physics world (a stack, a
// collision provoked by sweeping the arm through a cube).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>

#include "helpers.hpp"
#include "narrate/core/error.hpp"
#include "narrate/sim/checkers.hpp"

namespace narrate::sim {
namespace {

using ::testing::HasSubstr;
constexpr double kE = 0.04;
constexpr double kPi = std::numbers::pi;

Pose at(double x, double y, double z, double yaw = 0.0) {
  return {Vec3(x, y, z), Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()))};
}

StaticState cubes(const Pose& blue, const Pose& red, const Pose& green, const Pose& orange) {
  return {{{"blue_cube", blue}, {"red_cube", red}, {"green_cube", green}, {"orange_cube", orange}},
          {}};
}

std::string reasons(const Verdict& v) {
  std::string s;
  for (const auto& r : v.reasons) s += r + "; ";
  return s;
}

const Measure* measure(const Verdict& v, const std::string& fragment) {
  for (const auto& m : v.measures)
    if (m.name.find(fragment) != std::string::npos) return &m;
  return nullptr;
}

// ---- queries --------------------------------------------------------------------------------

TEST(Query, ReadsBasesAndKeeps) {
  EXPECT_EQ(parse_query(Task::Stack, default_query(Task::Stack)).stack_base, "blue_cube");
  EXPECT_EQ(parse_query(Task::Stack, "Stack everything on the GREEN cube").stack_base,
            "green_cube");
  EXPECT_EQ(parse_query(Task::Stack, "put the red cube on top of the orange one").stack_base,
            "orange_cube");
  const TaskQuery p = parse_query(Task::Pyramid, default_query(Task::Pyramid));
  EXPECT_THAT(p.pyramid_base, ::testing::UnorderedElementsAre("red_cube", "blue_cube"));
  EXPECT_TRUE(p.keep.empty());
  const TaskQuery k =
      parse_query(Task::Pyramid,
                  "build a pyramid with green and orange at the base, keep the orange cube at "
                  "its original position");
  EXPECT_THAT(k.pyramid_base, ::testing::UnorderedElementsAre("green_cube", "orange_cube"));
  EXPECT_THAT(k.keep, ::testing::ElementsAre("orange_cube"));
  EXPECT_TRUE(parse_query(Task::L, default_query(Task::L)).keep.empty());
}

TEST(Query, UndecidedBasesAreBadInput) {
  EXPECT_THROW(parse_query(Task::Stack, "stack all cubes"), InputError);
  EXPECT_THROW(parse_query(Task::Pyramid, "build a pyramid with the red cube at the base"),
               InputError);
  EXPECT_THROW(parse_query(Task::Pyramid, "build a pyramid of red, green and blue"), InputError);
}

TEST(Thresholds, PrintEveryValueInOnePlace) {
  const Thresholds t;
  const std::string text = t.to_string();
  for (const auto& [name, value] : t.entries()) EXPECT_THAT(text, HasSubstr(name + " = ")) << name;
  EXPECT_THAT(text, HasSubstr("column_xy = 0.5"));
  EXPECT_THAT(text, HasSubstr("drip_time = 0.25"));
  EXPECT_GE(t.entries().size(), 20u);
}

// ---- static cube states ---------------------------------------------------------------------

TEST(StackCheck, ACorrectColumnOnTheNamedBaseSucceeds) {
  const auto st = cubes(at(0.0, 0.0, kE / 2), at(0.003, -0.002, 1.5 * kE, 0.3),
                        at(-0.004, 0.001, 2.5 * kE), at(0.002, 0.004, 3.5 * kE, 0.7));
  const Verdict v =
      check_static(Task::Stack, parse_query(Task::Stack, default_query(Task::Stack)), st);
  EXPECT_TRUE(v.success) << reasons(v);
  EXPECT_FALSE(v.planning);
  ASSERT_NE(measure(v, "red_cube over blue_cube: xy offset"), nullptr);
  EXPECT_NEAR(measure(v, "red_cube over blue_cube: height step")->value, kE, 1e-12);
}

TEST(StackCheck, AnOffsetCubeFails) {
  const auto st = cubes(at(0.0, 0.0, kE / 2), at(0.003, 0.0, 1.5 * kE),
                        at(0.003 + 0.025, 0.0, 2.5 * kE), at(0.02, 0.0, 3.5 * kE));
  const Verdict v = check_static(Task::Stack, TaskQuery{}, st);
  EXPECT_FALSE(v.success);
  EXPECT_TRUE(v.planning);
  EXPECT_THAT(reasons(v), HasSubstr("green_cube"));
  EXPECT_FALSE(measure(v, "green_cube over red_cube: xy offset")->ok);
}

TEST(StackCheck, TheWrongBaseOrAGapFails) {
  // A perfect column, but on red while the query says blue.
  const auto on_red =
      cubes(at(0, 0, 1.5 * kE), at(0, 0, kE / 2), at(0, 0, 2.5 * kE), at(0, 0, 3.5 * kE));
  const Verdict wrong = check_static(Task::Stack, TaskQuery{}, on_red);
  EXPECT_FALSE(wrong.success);
  EXPECT_THAT(reasons(wrong), HasSubstr("red_cube is below the base blue_cube"));
  TaskQuery red;
  red.stack_base = "red_cube";
  EXPECT_TRUE(check_static(Task::Stack, red, on_red).success);
  // A cube hovering 1.5 edges above the one below.
  const auto gap =
      cubes(at(0, 0, kE / 2), at(0, 0, 1.5 * kE), at(0, 0, 2.5 * kE), at(0, 0, 4.0 * kE));
  EXPECT_FALSE(check_static(Task::Stack, TaskQuery{}, gap).success);
  // Cubes scattered on the table.
  const auto flat =
      cubes(at(0, 0, kE / 2), at(0.1, 0, kE / 2), at(0.2, 0, kE / 2), at(0.3, 0, kE / 2));
  EXPECT_FALSE(check_static(Task::Stack, TaskQuery{}, flat).success);
}

TEST(PyramidCheck, TwoAdjacentBasesAndATopSucceed) {
  const auto st = cubes(at(0.0, 0.0, kE / 2), at(0.0, 0.042, kE / 2, 0.2),
                        at(0.002, 0.021, 1.5 * kE), at(0.2, 0.2, kE / 2));
  const Verdict v =
      check_static(Task::Pyramid, parse_query(Task::Pyramid, default_query(Task::Pyramid)), st);
  EXPECT_TRUE(v.success) << reasons(v);
  EXPECT_THAT(measure(v, "(top)")->name, HasSubstr("green_cube"));
}

TEST(PyramidCheck, ApartBasesOrAnOffTopOrTheWrongBaseFail) {
  const TaskQuery q = parse_query(Task::Pyramid, default_query(Task::Pyramid));
  const auto apart =
      cubes(at(0, 0, kE / 2), at(0, 0.09, kE / 2), at(0, 0.045, 1.5 * kE), at(0.2, 0.2, kE / 2));
  EXPECT_FALSE(check_static(Task::Pyramid, q, apart).success);
  const auto off = cubes(at(0, 0, kE / 2), at(0, 0.042, kE / 2), at(0.03, 0.021, 1.5 * kE),
                         at(0.2, 0.2, kE / 2));
  EXPECT_FALSE(check_static(Task::Pyramid, q, off).success);
  // Green and orange form the pyramid, red and blue were asked for.
  const auto other =
      cubes(at(0.2, 0.2, kE / 2), at(0.3, 0.3, kE / 2), at(0, 0, kE / 2), at(0, 0.042, kE / 2));
  EXPECT_FALSE(check_static(Task::Pyramid, q, other).success);
}

TEST(PyramidCheck, KeepAtTheOriginalPositionIsEnforced) {
  const TaskQuery q = parse_query(Task::Pyramid,
                                  "build a pyramid with red and blue cube at the base and keep the "
                                  "blue cube at its original position");
  ASSERT_EQ(q.keep, std::vector<std::string>{"blue_cube"});
  StaticState st = cubes(at(0, 0, kE / 2), at(0, 0.042, kE / 2), at(0.001, 0.021, 1.5 * kE),
                         at(0.2, 0.2, kE / 2));
  EXPECT_THROW(check_static(Task::Pyramid, q, st), InputError);  // no initial poses
  st.initial = {{"blue_cube", at(0.004, 0.0, kE / 2)}};
  EXPECT_TRUE(check_static(Task::Pyramid, q, st).success);
  st.initial = {{"blue_cube", at(0.03, 0.0, kE / 2)}};
  const Verdict moved = check_static(Task::Pyramid, q, st);
  EXPECT_FALSE(moved.success);
  EXPECT_THAT(reasons(moved), HasSubstr("blue_cube moved"));
}

StaticState l_shape(double yaw, double corner_deg, double bend_deg = 0.0) {
  const double s = 0.045;
  const Eigen::Rotation2Dd R(yaw);
  const Eigen::Vector2d a(0, 0), m = R * Eigen::Vector2d(s, 0);
  const Eigen::Vector2d b =
      m + R * Eigen::Rotation2Dd(bend_deg * kPi / 180) * Eigen::Vector2d(s, 0);
  // The foot at the end `a`, turned `corner_deg` from the line.
  const Eigen::Vector2d f =
      a + R * Eigen::Rotation2Dd(corner_deg * kPi / 180) * Eigen::Vector2d(s, 0);
  auto p = [](const Eigen::Vector2d& v) { return at(v.x() + 0.1, v.y() - 0.05, kE / 2); };
  return cubes(p(a), p(m), p(b), p(f));
}

TEST(LCheck, AnLInAnyOrientationSucceeds) {
  for (double yaw : {0.0, 0.6, -2.0})
    for (double corner : {90.0, -90.0, 80.0}) {
      const Verdict v = check_static(Task::L, TaskQuery{}, l_shape(yaw, corner));
      EXPECT_TRUE(v.success) << "yaw " << yaw << " corner " << corner << ": " << reasons(v);
    }
}

TEST(LCheck, WrongLsFail) {
  // A straight line of four, a foot at 60 degrees, a bent line, a square, a lifted cube.
  EXPECT_FALSE(check_static(Task::L, TaskQuery{}, l_shape(0.0, 180.0)).success);
  EXPECT_FALSE(check_static(Task::L, TaskQuery{}, l_shape(0.3, 60.0)).success);
  EXPECT_FALSE(check_static(Task::L, TaskQuery{}, l_shape(0.3, 90.0, 30.0)).success);
  const auto square =
      cubes(at(0, 0, kE / 2), at(0.045, 0, kE / 2), at(0, 0.045, kE / 2), at(0.045, 0.045, kE / 2));
  EXPECT_FALSE(check_static(Task::L, TaskQuery{}, square).success);
  StaticState lifted = l_shape(0.0, 90.0);
  lifted.objects[2].pose.position.z() += kE;
  const Verdict v = check_static(Task::L, TaskQuery{}, lifted);
  EXPECT_FALSE(v.success);
  EXPECT_THAT(reasons(v), HasSubstr("not flat on the table"));
}

TEST(StaticCheck, MissingCubesAndOtherTasksAreBadInput) {
  StaticState st = l_shape(0.0, 90.0);
  st.objects.pop_back();
  EXPECT_THROW(check_static(Task::L, TaskQuery{}, st), InputError);
  EXPECT_THROW(check_static(Task::Clean, TaskQuery{}, l_shape(0.0, 90.0)), InputError);
}

// ---- episodes from synthetic snapshots ------------------------------------------------------

ContactSide robot_side(const std::string& robot, const std::string& link, bool finger) {
  return {robot, link, BodyKind::Robot, finger};
}
ContactSide object_side(const std::string& name, BodyKind kind = BodyKind::Object) {
  return {name, "", kind, false};
}
Contact touch(const ContactSide& a, const ContactSide& b, double impulse = 0.0) {
  Contact c;
  c.a = a;
  c.b = b;
  c.normal_impulse = impulse;
  return c;
}

// A snapshot of `scene` with some objects moved (others stay at their scene poses).
Snapshot snap(const SceneSpec& scene, double t,
              const std::vector<std::pair<std::string, Pose>>& moved,
              const std::vector<Contact>& contacts) {
  Snapshot s;
  s.t = t;
  for (const auto& o : scene.objects) {
    BodyMotion m{o.name, o.pose, Vec3::Zero(), Vec3::Zero(), o.fixed()};
    for (const auto& [n, p] : moved)
      if (n == o.name) m.pose = p;
    s.objects.push_back(m);
  }
  for (const auto& r : scene.robots) {
    GripperSnapshot g;
    g.robot = r.name;
    g.finger_links = {"panda_leftfinger", "panda_rightfinger"};
    s.grippers.push_back(g);
  }
  s.contacts = contacts;
  return s;
}

std::vector<Contact> held_by(const std::string& robot, const std::string& object) {
  return {touch(robot_side(robot, "panda_leftfinger", true), object_side(object), 0.04),
          touch(robot_side(robot, "panda_rightfinger", true), object_side(object), 0.04)};
}

TEST(CleanEpisode, BackAndForthWithTheHeldSpongeOnThePanSucceeds) {
  const SceneSpec scene = make_scene(Task::Clean, 1);
  const Pose pan = scene.object("pan")->pose;
  auto run = [&](double seconds, double amplitude, bool in_contact) {
    EpisodeMonitor m(scene, TaskQuery{});
    for (int i = 0; i <= static_cast<int>(seconds * 1000); ++i) {
      const double t = i * 1e-3;
      const Vec3 p = pan.position + Vec3(amplitude * std::sin(2 * kPi * 0.5 * t), 0, 0.023);
      auto c = held_by("panda", "sponge");
      if (in_contact) c.push_back(touch(object_side("sponge"), object_side("pan"), 0.001));
      m.observe(snap(scene, t, {{"sponge", Pose{p, Quat::Identity()}}}, c));
    }
    return m.verdict();
  };
  const Verdict ok = run(4.0, 0.05, true);  // 0.8 m of path, 3 reversals
  EXPECT_TRUE(ok.success) << reasons(ok);
  EXPECT_FALSE(ok.collision);
  EXPECT_GE(measure(ok, "direction reversals")->value, 2.0);
  const Verdict short_time = run(2.0, 0.05, true);
  EXPECT_FALSE(short_time.success);
  const Verdict wiggle = run(4.0, 0.008, true);  // under a centimetre each way: no real strokes
  EXPECT_FALSE(wiggle.success);
  const Verdict in_air = run(4.0, 0.05, false);
  EXPECT_FALSE(in_air.success);
  EXPECT_NEAR(measure(in_air, "held sponge on the pan")->value, 0.0, 1e-12);
}

TEST(CleanEpisode, OneClosedLoopAlsoCounts) {
  const SceneSpec scene = make_scene(Task::Clean, 1);
  const Pose pan = scene.object("pan")->pose;
  EpisodeMonitor m(scene, TaskQuery{});
  for (int i = 0; i <= 4000; ++i) {
    const double t = i * 1e-3, a = 2 * kPi * t / 4.0;  // one circle of radius 6 cm in 4 s
    const Vec3 p = pan.position + Vec3(0.06 * std::cos(a), 0.06 * std::sin(a), 0.023);
    auto c = held_by("panda", "sponge");
    c.push_back(touch(object_side("sponge"), object_side("pan")));
    m.observe(snap(scene, t, {{"sponge", Pose{p, Quat::Identity()}}}, c));
  }
  const Verdict v = m.verdict();
  EXPECT_TRUE(v.success) << reasons(v);
  EXPECT_LT(measure(v, "direction reversals")->value, 2.0);
  EXPECT_GT(measure(v, "largest turn")->value, 330.0);
}

TEST(MoveWetEpisode, TheSpongeTravelsOverThePanIntoTheSink) {
  const SceneSpec scene = make_scene(Task::MoveWet, 1);
  const Pose sponge0 = scene.object("sponge")->pose;
  const Pose sink = scene.object("sink")->pose;
  // The pan is carried under the sponge all the way (its path is the sponge's, 6 cm lower).
  auto run = [&](double outside_seconds, const Vec3& end) {
    EpisodeMonitor m(scene, TaskQuery{});
    const int n = 3000;
    for (int i = 0; i <= n + 500; ++i) {
      const double t = i * 1e-3;
      const double s = std::min(1.0, static_cast<double>(i) / n);
      Vec3 sp = (1 - s) * (sponge0.position + Vec3(0, 0, 0.1)) + s * (end + Vec3(0, 0, 0.1));
      std::vector<Contact> c = held_by("left", "sponge");
      Vec3 pan = sp - Vec3(0, 0, 0.06);
      // Midway (well away from where the sponge rested) the pan lags far behind for a while.
      if (t >= 1.0 && t < 1.0 + outside_seconds) pan += Vec3(0.4, 0, 0);
      if (i > n) {  // released into the sink (or wherever `end` is)
        sp = end;
        c = {touch(object_side("sponge"), object_side("sink", BodyKind::Fixture))};
      }
      auto h = held_by("right", "pan");
      c.insert(c.end(), h.begin(), h.end());
      m.observe(snap(scene, t,
                     {{"sponge", Pose{sp, Quat::Identity()}}, {"pan", Pose{pan, Quat::Identity()}}},
                     c));
    }
    return m.verdict();
  };
  const Vec3 basin = sink.position + Vec3(0, 0, -0.13);
  const Verdict ok = run(0.0, basin);
  EXPECT_TRUE(ok.success) << reasons(ok);
  const Verdict dripped = run(0.5, basin);
  EXPECT_FALSE(dripped.success);
  EXPECT_GT(measure(dripped, "drip time")->value, 0.25);
  const Verdict missed = run(0.0, sink.position + Vec3(0.0, 0.4, 0.02));
  EXPECT_FALSE(missed.success);
  EXPECT_THAT(reasons(missed), HasSubstr("not in the sink"));
}

// DESIGN §4's drip rule: only an uncovered sponge away from its place and off the table drips.
TEST(MoveWetEpisode, DripCountsOnlyAwayFromTheRestingPlaceAndOutsidePanAndSink) {
  const SceneSpec scene = make_scene(Task::MoveWet, 1);
  const Pose sponge0 = scene.object("sponge")->pose;
  const Pose sink = scene.object("sink")->pose;
  const Vec3 pan_far = scene.object("pan")->pose.position;  // where the pan stays, uncovering
  // One second of the held sponge on a path (start -> end, linear), pan left where it is.
  auto drip_of = [&](const Vec3& from, const Vec3& to) {
    EpisodeMonitor m(scene, TaskQuery{});
    m.observe(snap(scene, 0.0, {{"sponge", sponge0}, {"pan", Pose{pan_far, Quat::Identity()}}},
                   {touch(object_side("sponge"), object_side("table", BodyKind::Fixture))}));
    for (int i = 1; i <= 1000; ++i) {
      const double s = i / 1000.0;
      m.observe(snap(scene, i * 1e-3,
                     {{"sponge", Pose{(1 - s) * from + s * to, Quat::Identity()}},
                      {"pan", Pose{pan_far, Quat::Identity()}}},
                     held_by("left", "sponge")));
    }
    return measure(m.verdict(), "drip time")->value;
  };
  // Away from the pan, so that the paths below are over neither the pan nor the sink.
  Vec3 away = sponge0.position - pan_far;
  away.z() = 0.0;
  away.normalize();
  const Vec3 up = sponge0.position + Vec3(0, 0, 0.15);
  const Vec3 far = up + 0.16 * away;
  const Vec3 sink_half = scene.geometry.sink_inner_half;
  for (const Vec3& p : {up, far})
    ASSERT_FALSE(std::abs(p.x() - sink.position.x()) <= sink_half.x() &&
                 std::abs(p.y() - sink.position.y()) <= sink_half.y());
  EXPECT_EQ(drip_of(sponge0.position, up), 0.0) << "straight up from its place is exempt";
  EXPECT_EQ(drip_of(up, up + 0.04 * away), 0.0) << "within 5 cm of its place";
  EXPECT_NEAR(drip_of(up + 0.06 * away, far), 1.0, 2e-3) << "uncovered, away from its place";
  const Vec3 above_basin = sink.position + Vec3(0, 0, 0.3);
  EXPECT_EQ(drip_of(above_basin, above_basin + Vec3(0, 0, -0.2)), 0.0)
      << "the column above the basin counts as the sink";
}

TEST(CookSteakEpisode, PanOnTheBurnerThenSteakInThePan) {
  const SceneSpec scene = make_scene(Task::CookSteak, 1);
  const ObjectSpec& stove = *scene.object("stove");
  const Pose burner = stove.pose * stove.frames[0].pose;
  const Pose pan0 = scene.object("pan")->pose, steak0 = scene.object("steak")->pose;
  // Phase 1 carries the pan (held by both arms) to `pan_end`; phase 2 carries the steak into it.
  auto run = [&](const Vec3& pan_end, bool steak_first, double tilt_deg) {
    EpisodeMonitor m(scene, TaskQuery{});
    const int n = 2000;
    Pose pan = pan0, steak = steak0;
    for (int i = 0; i <= 3 * n; ++i) {
      const double t = i * 1e-3;
      std::vector<Contact> c;
      const int pan_phase = steak_first ? 1 : 0;
      const int phase = i / n;
      const double s = static_cast<double>(i % n) / n;
      if (phase == pan_phase) {
        pan.position = (1 - s) * pan0.position + s * pan_end + Vec3(0, 0, 0.08 * std::sin(kPi * s));
        if (steak_first) steak.position = pan.position + Vec3(0, 0, 0.017);  // carried along
        pan.orientation =
            Quat(Eigen::AngleAxisd(tilt_deg * kPi / 180 * std::sin(kPi * s), Vec3::UnitX()));
        for (const char* r : {"left", "right"}) {
          auto h = held_by(r, "pan");
          c.insert(c.end(), h.begin(), h.end());
        }
      } else if (phase == 1 - pan_phase) {
        const Vec3 in_pan = pan.position + Vec3(0, 0, 0.017);
        steak.position =
            (1 - s) * steak0.position + s * in_pan + Vec3(0, 0, 0.1 * std::sin(kPi * s));
        auto h = held_by("right", "steak");
        c.insert(c.end(), h.begin(), h.end());
        c.push_back(touch(object_side("pan"), object_side("stove", BodyKind::Fixture)));
        if (phase == 0) c.back().b = object_side("table", BodyKind::Fixture);
      } else {
        c.push_back(
            touch(object_side("pan"),
                  object_side(pan.position.x() > 0.1 ? "stove" : "table", BodyKind::Fixture)));
        c.push_back(touch(object_side("steak"), object_side("pan")));
      }
      if (phase >= 2) steak.position = pan.position + Vec3(0, 0, 0.017);
      m.observe(snap(scene, t, {{"pan", pan}, {"steak", steak}}, c));
    }
    return m.verdict();
  };
  const Verdict ok = run(burner.position, false, 0.0);
  EXPECT_TRUE(ok.success) << reasons(ok);
  const Verdict off = run(burner.position + Vec3(-0.08, 0, 0), false, 0.0);  // pan off the burner
  EXPECT_FALSE(off.success);
  EXPECT_THAT(reasons(off), HasSubstr("not on the burner"));
  const Verdict order = run(burner.position, true, 0.0);  // steak first, then the pan
  EXPECT_FALSE(order.success);
  EXPECT_THAT(reasons(order), HasSubstr("before the pan reached the burner"));
  const Verdict tilted = run(burner.position, false, 25.0);
  EXPECT_FALSE(tilted.success);
  EXPECT_THAT(reasons(tilted), HasSubstr("tilted"));
}

TEST(CookSteakEpisode, ADroppedPanFails) {
  const SceneSpec scene = make_scene(Task::CookSteak, 1);
  Pose pan = scene.object("pan")->pose;
  EpisodeMonitor m(scene, TaskQuery{});
  for (int i = 0; i < 600; ++i) {
    const double t = i * 1e-3;
    std::vector<Contact> c;
    if (i < 300) {  // lifted by both arms
      pan.position.z() = 0.1 * i / 300.0;
      for (const char* r : {"left", "right"}) {
        auto h = held_by(r, "pan");
        c.insert(c.end(), h.begin(), h.end());
      }
    } else {  // let go: it falls for 0.14 s before it lands
      pan.position.z() = std::max(0.0, 0.1 - 0.5 * 9.81 * (t - 0.3) * (t - 0.3));
      if (pan.position.z() == 0.0)
        c.push_back(touch(object_side("pan"), object_side("table", BodyKind::Fixture)));
    }
    m.observe(snap(scene, t, {{"pan", pan}}, c));
  }
  const Verdict v = m.verdict();
  EXPECT_FALSE(v.success);
  EXPECT_THAT(reasons(v), HasSubstr("dropped"));
}

TEST(Collisions, ArmToArmContactWithAnImpulseIsCo) {
  const SceneSpec scene = make_scene(Task::CookSteak, 1);
  EpisodeMonitor m(scene, TaskQuery{});
  for (int i = 0; i < 50; ++i)
    m.observe(snap(scene, i * 1e-3, {},
                   {touch(robot_side("left", "panda_link5", false),
                          robot_side("right", "panda_link6", false), 0.002)}));
  const Verdict v = m.verdict();
  EXPECT_TRUE(v.collision);
  ASSERT_FALSE(v.collisions.empty());
  EXPECT_THAT(v.collisions[0], HasSubstr("left/panda_link5 hit right"));
}

TEST(Collisions, FingertipsMayBrushTheTableButNotPressOnIt) {
  const SceneSpec scene = make_scene(Task::Stack, 1);
  auto run = [&](double impulse_per_step) {
    EpisodeMonitor m(scene, TaskQuery{});
    for (int i = 0; i < 100; ++i)
      m.observe(snap(scene, i * 1e-3, {},
                     {touch(robot_side("panda", "panda_leftfinger", true),
                            object_side("table", BodyKind::Fixture), impulse_per_step)}));
    return m.verdict();
  };
  EXPECT_FALSE(run(0.001).collision);  // 1 N for 0.1 s
  EXPECT_TRUE(run(0.01).collision);    // 10 N for 0.1 s
}

// ---- episodes in the physics world ----------------------------------------------------------

// Observes `steps` physics steps.
void run(World& w, EpisodeMonitor& m, const std::vector<std::string>& robots, double seconds) {
  const testing::JointPd pd = testing::JointPd::panda();
  testing::hold_arms(w, robots, seconds, pd, [&] { m.observe(w.snapshot()); });
}

TEST(WorldEpisode, APlacedStackSettlesAndSucceeds) {
  const SceneSpec scene = make_scene(Task::Stack, 8);
  World w = build_world(scene);
  EpisodeMonitor m(scene, parse_query(Task::Stack, scene.query));
  m.observe(w.snapshot());
  const Vec3 b = w.object_pose("blue_cube").position;
  const double yaw = w.object_pose("blue_cube").yaw();
  int level = 1;
  for (const char* c : {"red_cube", "orange_cube", "green_cube"}) {
    w.set_object_pose(
        c, at(b.x() + 0.002 * level, b.y(), kE / 2 + level * kE + 1e-4, yaw + 0.1 * level));
    ++level;
  }
  run(w, m, {"panda"}, 1.5);
  const Verdict v = m.verdict();
  EXPECT_TRUE(v.success) << reasons(v);
  EXPECT_FALSE(v.collision);
  EXPECT_NEAR(w.object_pose("green_cube").position.z(), 3.5 * kE, 2e-3);
}

TEST(WorldEpisode, AnArmSweptThroughTheBaseCubeIsACollision) {
  const SceneSpec scene = make_scene(Task::Stack, 8);
  World w = build_world(scene);
  EpisodeMonitor m(scene, parse_query(Task::Stack, scene.query));
  const testing::JointPd pd = testing::JointPd::panda();
  auto observe = [&] { m.observe(w.snapshot()); };
  observe();
  const Vec3 c = w.object_pose("blue_cube").position;
  testing::move_tcp(w, "panda", Pose{c + Vec3(-0.1, 0, 0.1), testing::down(kPi / 2)}, 1.2, pd, 0.1,
                    observe);
  testing::move_tcp(w, "panda", Pose{c + Vec3(-0.1, 0, 0.02), testing::down(kPi / 2)}, 0.6, pd, 0.1,
                    observe);
  // A straight sweep at cube height, fingers in line with it (an open gripper sideways would let
  // the cube pass between its fingers).
  for (int k = 1; k <= 11; ++k)
    testing::move_tcp(w, "panda", Pose{c + Vec3(-0.1 + 0.02 * k, 0, 0.02), testing::down(kPi / 2)},
                      0.15, pd, 0.0, observe);
  testing::hold_arms(w, {"panda"}, 0.5, pd, observe);
  const Verdict v = m.verdict();
  EXPECT_TRUE(v.collision);
  EXPECT_FALSE(v.success);
  ASSERT_FALSE(v.collisions.empty());
  std::string all;
  for (const auto& s : v.collisions) all += s + "\n";
  EXPECT_THAT(all, HasSubstr("blue_cube was knocked"));
  EXPECT_THAT(all, HasSubstr("panda/"));
  EXPECT_GT(measure(v, "collision events")->value, 0.0);
}

TEST(WorldEpisode, MovingThroughFreeSpaceIsNoCollision) {
  const SceneSpec scene = make_scene(Task::Stack, 8);
  World w = build_world(scene);
  EpisodeMonitor m(scene, parse_query(Task::Stack, scene.query));
  const testing::JointPd pd = testing::JointPd::panda();
  auto observe = [&] { m.observe(w.snapshot()); };
  observe();
  const Vec3 c = w.object_pose("blue_cube").position;
  testing::move_tcp(w, "panda", Pose{c + Vec3(-0.1, 0, 0.15), testing::down(0.0)}, 1.0, pd, 0.2,
                    observe);
  testing::move_tcp(w, "panda", Pose{c + Vec3(0.12, 0, 0.15), testing::down(0.0)}, 0.8, pd, 0.5,
                    observe);
  const Verdict v = m.verdict();
  EXPECT_FALSE(v.collision) << (v.collisions.empty() ? "" : v.collisions[0]);
  EXPECT_TRUE(v.planning);  // nothing was stacked
}

TEST(WorldEpisode, PickingAndPlacingACubeIsNoCollision) {
  const SceneSpec scene = make_scene(Task::Stack, 8);
  World w = build_world(scene);
  EpisodeMonitor m(scene, parse_query(Task::Stack, scene.query));
  const testing::JointPd pd = testing::JointPd::panda();
  auto observe = [&] { m.observe(w.snapshot()); };
  observe();
  const Pose red = w.object_pose("red_cube"), blue = w.object_pose("blue_cube");
  const double yaw = std::remainder(red.yaw(), kPi / 2),
               place_yaw = std::remainder(blue.yaw(), kPi / 2);
  testing::move_tcp(w, "panda", Pose{red.position + Vec3(0, 0, 0.1), testing::down(yaw)}, 1.2, pd,
                    0.1, observe);
  testing::move_tcp(w, "panda", Pose{red.position, testing::down(yaw)}, 0.8, pd, 0.2, observe);
  w.set_gripper("panda", {0.0, 40.0});
  testing::hold_arms(w, {"panda"}, 0.6, pd, observe);
  testing::move_tcp(w, "panda", Pose{red.position + Vec3(0, 0, 0.12), testing::down(yaw)}, 0.8, pd,
                    0.1, observe);
  testing::move_tcp(w, "panda", Pose{blue.position + Vec3(0, 0, 0.12), testing::down(place_yaw)},
                    1.2, pd, 0.1, observe);
  testing::move_tcp(w, "panda",
                    Pose{blue.position + Vec3(0, 0, kE + 0.002), testing::down(place_yaw)}, 0.8, pd,
                    0.3, observe);
  w.set_gripper("panda", {0.08, 40.0});
  testing::hold_arms(w, {"panda"}, 0.6, pd, observe);
  testing::move_tcp(w, "panda", Pose{blue.position + Vec3(0, 0, 0.15), testing::down(place_yaw)},
                    0.8, pd, 0.5, observe);
  const Verdict v = m.verdict();
  EXPECT_FALSE(v.collision) << (v.collisions.empty() ? "" : v.collisions[0]);
  EXPECT_TRUE(measure(v, "red_cube over blue_cube: xy offset")->ok);
  EXPECT_TRUE(measure(v, "red_cube over blue_cube: height step")->ok);
  EXPECT_FALSE(v.success);  // two cubes are still on the table
}

}  // namespace
}  // namespace narrate::sim
