// The Cook Steak judge: the pan on the burner first, then the steak in the pan; the pan never
// tilted more than 20 degrees nor dropped.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>

#include "judge_helpers.hpp"

namespace narrate::sim {
namespace {

using ::testing::HasSubstr;
using namespace testing;  // the judges' test helpers (judge_helpers.hpp)

constexpr double kPi = std::numbers::pi;

Pose burner_of(const SceneSpec& scene) {
  const ObjectSpec& stove = *scene.object("stove");
  return stove.pose * stove.frames[0].pose;
}

// Phase 1 carries the pan (held by both arms) to `pan_end`; phase 2 carries the steak into it
// (or the other way round when `steak_first`); phase 3 rests.
Verdict cook(const Vec3& pan_end, bool steak_first, double tilt_deg) {
  const SceneSpec scene = make_scene(Task::CookSteak, 1);
  const Pose pan0 = scene.object("pan")->pose, steak0 = scene.object("steak")->pose;
  testing::JudgeRun m(scene);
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
      steak.position = (1 - s) * steak0.position + s * in_pan + Vec3(0, 0, 0.1 * std::sin(kPi * s));
      auto h = held_by("right", "steak");
      c.insert(c.end(), h.begin(), h.end());
      c.push_back(touch(object_side("pan"), object_side("stove", BodyKind::Fixture)));
      if (phase == 0) c.back().b = object_side("table", BodyKind::Fixture);
    } else {
      c.push_back(touch(object_side("pan"), object_side(pan.position.x() > 0.1 ? "stove" : "table",
                                                        BodyKind::Fixture)));
      c.push_back(touch(object_side("steak"), object_side("pan")));
    }
    if (phase >= 2) steak.position = pan.position + Vec3(0, 0, 0.017);
    m.observe(snap(scene, t, {{"pan", pan}, {"steak", steak}}, c));
  }
  return m.verdict();
}

TEST(CookSteakJudge, PanOnTheBurnerThenSteakInThePanSucceeds) {
  const Verdict ok = cook(burner_of(make_scene(Task::CookSteak, 1)).position, false, 0.0);
  EXPECT_TRUE(ok.success) << reasons(ok);
  ASSERT_NE(measure(ok, "pan on the burner since"), nullptr);
  EXPECT_LT(measure(ok, "pan on the burner since")->value,
            measure(ok, "steak in the pan since")->value);
}

TEST(CookSteakJudge, OffTheBurnerTheWrongOrderOrATiltedPanFails) {
  const Vec3 burner = burner_of(make_scene(Task::CookSteak, 1)).position;
  const Verdict off = cook(burner + Vec3(-0.08, 0, 0), false, 0.0);
  EXPECT_FALSE(off.success);
  EXPECT_THAT(reasons(off), HasSubstr("not on the burner"));
  const Verdict order = cook(burner, true, 0.0);  // steak first, then the pan
  EXPECT_FALSE(order.success);
  EXPECT_THAT(reasons(order), HasSubstr("before the pan reached the burner"));
  const Verdict tilted = cook(burner, false, 25.0);
  EXPECT_FALSE(tilted.success);
  EXPECT_THAT(reasons(tilted), HasSubstr("tilted"));
  const Verdict tipped = cook(burner, false, 15.0);  // under 20 degrees on the way
  EXPECT_TRUE(tipped.success) << reasons(tipped);
}

TEST(CookSteakJudge, ADroppedPanFails) {
  const SceneSpec scene = make_scene(Task::CookSteak, 1);
  Pose pan = scene.object("pan")->pose;
  testing::JudgeRun m(scene);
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
  EXPECT_GT(measure(v, "longest unheld flight")->value, 0.1);
}

TEST(CookSteakJudge, AStoveWithoutABurnerOrAMissingSteakIsBadInput) {
  const SceneSpec scene = make_scene(Task::CookSteak, 1);
  SceneSpec bare = scene;
  for (auto& o : bare.objects)
    if (o.name == "stove") o.frames.clear();
  EXPECT_THAT(testing::judge_error(bare), HasSubstr("no frame 'burner'"));
  EXPECT_THAT(testing::judge_error(testing::without(scene, "steak")), HasSubstr("'steak'"));
  EXPECT_THAT(testing::judge_error(testing::without(scene, "stove")), HasSubstr("'stove'"));
  EXPECT_THAT(testing::JudgeRun(scene).targets(), ::testing::ElementsAre("pan", "steak"));
}

}  // namespace
}  // namespace narrate::sim
