// The Clean judge: the held sponge on the pan for long enough, far enough, back and forth or in
// a loop.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>

#include "judge_helpers.hpp"

namespace narrate::sim {
namespace {

using ::testing::HasSubstr;
using namespace testing;  // the judges' test helpers (judge_helpers.hpp)

constexpr double kPi = std::numbers::pi;

// `seconds` of the sponge going back and forth over the pan (amplitude in m, 0.5 Hz), held when
// `held`, touching the pan when `in_contact`.
Verdict strokes(double seconds, double amplitude, bool in_contact, bool held = true) {
  const SceneSpec scene = make_scene(Task::Clean, 1);
  const Pose pan = scene.object("pan")->pose;
  testing::JudgeRun run(scene);
  for (int i = 0; i <= static_cast<int>(seconds * 1000); ++i) {
    const double t = i * 1e-3;
    const Vec3 p = pan.position + Vec3(amplitude * std::sin(2 * kPi * 0.5 * t), 0, 0.023);
    std::vector<Contact> c;
    if (held) c = held_by("panda", "sponge");
    if (in_contact) c.push_back(touch(object_side("sponge"), object_side("pan"), 0.001));
    run.observe(snap(scene, t, {{"sponge", Pose{p, Quat::Identity()}}}, c));
  }
  return run.verdict();
}

TEST(CleanJudge, BackAndForthWithTheHeldSpongeOnThePanSucceeds) {
  const Verdict ok = strokes(4.0, 0.05, true);  // 0.8 m of path, 3 reversals
  EXPECT_TRUE(ok.success) << reasons(ok);
  ASSERT_NE(measure(ok, "direction reversals"), nullptr);
  EXPECT_GE(measure(ok, "direction reversals")->value, 2.0);
  EXPECT_NEAR(measure(ok, "held sponge on the pan")->value, 4.0, 2e-3);
}

TEST(CleanJudge, TooShortTooSmallInTheAirOrUnheldFails) {
  const Verdict short_time = strokes(2.0, 0.05, true);
  EXPECT_FALSE(short_time.success);
  EXPECT_THAT(reasons(short_time), HasSubstr("held sponge on the pan"));
  const Verdict wiggle = strokes(4.0, 0.008, true);  // under a centimetre each way: no strokes
  EXPECT_FALSE(wiggle.success);
  EXPECT_THAT(reasons(wiggle), HasSubstr("sponge path"));
  const Verdict in_air = strokes(4.0, 0.05, false);
  EXPECT_FALSE(in_air.success);
  EXPECT_NEAR(measure(in_air, "held sponge on the pan")->value, 0.0, 1e-12);
  const Verdict pushed = strokes(4.0, 0.05, true, false);  // on the pan, but nobody holds it
  EXPECT_FALSE(pushed.success);
  EXPECT_NEAR(measure(pushed, "held sponge on the pan")->value, 0.0, 1e-12);
}

TEST(CleanJudge, OneClosedLoopAlsoCounts) {
  const SceneSpec scene = make_scene(Task::Clean, 1);
  const Pose pan = scene.object("pan")->pose;
  testing::JudgeRun run(scene);
  for (int i = 0; i <= 4000; ++i) {
    const double t = i * 1e-3, a = 2 * kPi * t / 4.0;  // one circle of radius 6 cm in 4 s
    const Vec3 p = pan.position + Vec3(0.06 * std::cos(a), 0.06 * std::sin(a), 0.023);
    auto c = held_by("panda", "sponge");
    c.push_back(touch(object_side("sponge"), object_side("pan")));
    run.observe(snap(scene, t, {{"sponge", Pose{p, Quat::Identity()}}}, c));
  }
  const Verdict v = run.verdict();
  EXPECT_TRUE(v.success) << reasons(v);
  EXPECT_LT(measure(v, "direction reversals")->value, 2.0);
  EXPECT_GT(measure(v, "largest turn")->value, 330.0);
}

TEST(CleanJudge, ASceneWithoutSpongeOrPanIsBadInput) {
  const SceneSpec scene = make_scene(Task::Clean, 1);
  EXPECT_THAT(testing::judge_error(testing::without(scene, "pan")),
              HasSubstr("the clean task needs an object 'pan'"));
  EXPECT_THAT(testing::judge_error(testing::without(scene, "sponge")), HasSubstr("'sponge'"));
  EXPECT_THAT(testing::JudgeRun(scene).targets(), ::testing::ElementsAre("sponge"));
}

}  // namespace
}  // namespace narrate::sim
