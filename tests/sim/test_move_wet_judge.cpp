// The Move Wet judge (DESIGN §4): the sponge ends in the sink and drips for at most 0.25 s,
// drip time counting only off the table, away from its resting place, and over neither the pan's
// opening nor the sink.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "judge_helpers.hpp"

namespace narrate::sim {
namespace {

using ::testing::HasSubstr;
using namespace testing;  // the judges' test helpers (judge_helpers.hpp)

TEST(MoveWetJudge, TheSpongeTravelsOverThePanIntoTheSink) {
  const SceneSpec scene = make_scene(Task::MoveWet, 1);
  const Pose sponge0 = scene.object("sponge")->pose;
  const Pose sink = scene.object("sink")->pose;
  // The pan is carried under the sponge all the way (its path is the sponge's, 6 cm lower).
  auto run = [&](double outside_seconds, const Vec3& end) {
    testing::JudgeRun m(scene);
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
  ASSERT_NE(measure(dripped, "drip time"), nullptr);
  EXPECT_GT(measure(dripped, "drip time")->value, 0.25);
  EXPECT_THAT(reasons(dripped), HasSubstr("dripped for"));
  const Verdict missed = run(0.0, sink.position + Vec3(0.0, 0.4, 0.02));
  EXPECT_FALSE(missed.success);
  EXPECT_THAT(reasons(missed), HasSubstr("not in the sink"));
}

// DESIGN §4's drip rule: only an uncovered sponge away from its place and off the table drips.
TEST(MoveWetJudge, DripCountsOnlyAwayFromTheRestingPlaceAndOutsidePanAndSink) {
  const SceneSpec scene = make_scene(Task::MoveWet, 1);
  const Pose sponge0 = scene.object("sponge")->pose;
  const Pose sink = scene.object("sink")->pose;
  const Vec3 pan_far = scene.object("pan")->pose.position;  // where the pan stays, uncovering
  // One second of the held sponge on a path (start -> end, linear), pan left where it is.
  auto drip_of = [&](const Vec3& from, const Vec3& to, bool on_table = false) {
    testing::JudgeRun m(scene);
    m.observe(snap(scene, 0.0, {{"sponge", sponge0}, {"pan", Pose{pan_far, Quat::Identity()}}},
                   {touch(object_side("sponge"), object_side("table", BodyKind::Fixture))}));
    for (int i = 1; i <= 1000; ++i) {
      const double s = i / 1000.0;
      auto c = held_by("left", "sponge");
      if (on_table)
        c.push_back(touch(object_side("sponge"), object_side("table", BodyKind::Fixture)));
      m.observe(snap(scene, i * 1e-3,
                     {{"sponge", Pose{(1 - s) * from + s * to, Quat::Identity()}},
                      {"pan", Pose{pan_far, Quat::Identity()}}},
                     c));
    }
    const Verdict v = m.verdict();
    const Measure* drip = measure(v, "drip time");
    return drip ? drip->value : -1.0;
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
  Vec3 slide_from = sponge0.position + 0.06 * away, slide_to = sponge0.position + 0.16 * away;
  EXPECT_EQ(drip_of(slide_from, slide_to, true), 0.0) << "slid along the table: not off it";
  const Vec3 above_basin = sink.position + Vec3(0, 0, 0.3);
  EXPECT_EQ(drip_of(above_basin, above_basin + Vec3(0, 0, -0.2)), 0.0)
      << "the column above the basin counts as the sink";
}

TEST(MoveWetJudge, CarriedOverThePansOpeningItDoesNotDrip) {
  const SceneSpec scene = make_scene(Task::MoveWet, 1);
  const Pose sponge0 = scene.object("sponge")->pose;
  const Pose sink = scene.object("sink")->pose;
  // The sponge 30 cm from its place, not over the sink; 4 cm above the pan's base, the pan under
  // it, tilted.
  const Vec3 sp = sponge0.position + Vec3(0.0, -0.3, 0.1);
  const Vec3 sink_half = scene.geometry.sink_inner_half;
  ASSERT_FALSE(std::abs(sp.x() - sink.position.x()) <= sink_half.x() &&
               std::abs(sp.y() - sink.position.y()) <= sink_half.y());
  testing::JudgeRun m(scene);
  m.observe(snap(scene, 0.0, {}, {}));
  for (int i = 1; i <= 1000; ++i) {
    const Pose pan{sp - Vec3(0.02, 0.0, 0.04), Quat(Eigen::AngleAxisd(0.1, Vec3::UnitX()))};
    m.observe(snap(scene, i * 1e-3, {{"sponge", Pose{sp, Quat::Identity()}}, {"pan", pan}},
                   held_by("left", "sponge")));
  }
  EXPECT_EQ(measure(m.verdict(), "drip time")->value, 0.0);
  // The same path with the pan left behind drips all the way.
  testing::JudgeRun uncovered(scene);
  uncovered.observe(snap(scene, 0.0, {}, {}));
  for (int i = 1; i <= 1000; ++i)
    uncovered.observe(
        snap(scene, i * 1e-3, {{"sponge", Pose{sp, Quat::Identity()}}}, held_by("left", "sponge")));
  EXPECT_NEAR(measure(uncovered.verdict(), "drip time")->value, 1.0, 2e-3);
}

TEST(MoveWetJudge, ASceneWithoutTheSinkIsBadInput) {
  const SceneSpec scene = make_scene(Task::MoveWet, 1);
  EXPECT_THAT(testing::judge_error(testing::without(scene, "sink")),
              HasSubstr("the wet task needs an object 'sink'"));
  EXPECT_THAT(testing::judge_error(testing::without(scene, "pan")), HasSubstr("'pan'"));
  EXPECT_THAT(testing::JudgeRun(scene).targets(), ::testing::ElementsAre("sponge", "pan"));
}

}  // namespace
}  // namespace narrate::sim
