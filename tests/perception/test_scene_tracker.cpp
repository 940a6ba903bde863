// The scene tracker: held objects carried with the hand, estimates aging into stale ones,
// fixtures from the description, a never-seen object left out.

#include <gtest/gtest.h>

#include <cmath>

#include "narrate/perception/scene_tracker.hpp"

namespace narrate::perception {
namespace {

DescribedObject movable(const std::string& name, double size, const std::string& parent = "") {
  DescribedObject d;
  d.state.name = name;
  d.state.size = size;
  d.state.parent = parent;
  d.symmetry = 4;
  return d;
}

DescribedObject fixture(const std::string& name, const Vec3& at) {
  DescribedObject d;
  d.state.name = name;
  d.state.position = at;
  d.fixed = true;
  return d;
}

ObjectEstimate seen(const std::string& name, const Vec3& at, double t, double yaw = 0.0) {
  ObjectEstimate e;
  e.name = name;
  e.position = at;
  e.yaw = yaw;
  e.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  e.stamp = t;
  e.cameras = {"front", "side"};
  e.confidence = 0.9;
  return e;
}

SceneEstimate estimate_of(double t, std::vector<ObjectEstimate> objects) {
  SceneEstimate s;
  s.stamp = t;
  s.objects = std::move(objects);
  return s;
}

ArmState arm(const Vec3& tcp, double width, double psi = 0.0) {
  ArmState a;
  a.position = tcp;
  a.gripper_width = width;
  a.psi = psi;
  return a;
}

const ObjectState* find(const std::vector<ObjectState>& v, const std::string& name) {
  for (const auto& o : v)
    if (o.name == name) return &o;
  return nullptr;
}

SceneTracker cube_and_table(TrackingOptions options = {}) {
  return SceneTracker(
      {fixture("table", Vec3(0, 0, -0.02)), movable("red_cube", 0.04), movable("blue_cube", 0.04)},
      options);
}

// Every yaw taken replaces the one held (no mean over views): for the rules of what is taken.
TrackingOptions yaw_replaced() {
  TrackingOptions o;
  o.yaw_memory = 0.0;
  return o;
}

TEST(SceneTracker, ListsSeenObjectsInDescribedOrderWithTheirProvenance) {
  SceneTracker tracker = cube_and_table();
  tracker.update(estimate_of(0.0, {seen("red_cube", Vec3(0.5, 0.1, 0.02), 0.0)}),
                 {arm(Vec3(0.3, 0, 0.4), 0.08)});
  const auto objects = tracker.objects(0.0, {arm(Vec3(0.3, 0, 0.4), 0.08)});
  ASSERT_EQ(objects.size(), 2u);  // blue_cube was never seen: left out
  EXPECT_EQ(objects[0].name, "table");
  EXPECT_EQ(objects[1].name, "red_cube");
  EXPECT_DOUBLE_EQ(objects[1].size, 0.04);  // from the description
  EXPECT_EQ(objects[1].cameras, (std::vector<std::string>{"front", "side"}));
  EXPECT_DOUBLE_EQ(objects[1].confidence, 0.9);
  EXPECT_FALSE(objects[1].stale);
  EXPECT_FALSE(objects[1].held);
}

TEST(SceneTracker, AnObjectNotObservedForLongerThanTheLimitIsStale) {
  SceneTracker tracker = cube_and_table();
  const ArmState away = arm(Vec3(0.3, 0, 0.4), 0.08);
  tracker.update(estimate_of(0.0, {seen("red_cube", Vec3(0.5, 0.1, 0.02), 0.0)}), {away});
  ASSERT_LT(tracker.options().stale_after_s, 1.0);
  tracker.update(estimate_of(0.4, {}), {away});
  EXPECT_FALSE(find(tracker.objects(0.4, {away}), "red_cube")->stale);
  tracker.update(estimate_of(1.0, {}), {away});
  const ObjectState* red = find(tracker.objects(1.0, {away}), "red_cube");
  ASSERT_NE(red, nullptr);
  EXPECT_TRUE(red->stale);
  EXPECT_DOUBLE_EQ(red->stamp, 0.0);
  EXPECT_DOUBLE_EQ(red->position.x(), 0.5);  // where it was last seen
  // Seen again: fresh.
  tracker.update(estimate_of(1.1, {seen("red_cube", Vec3(0.5, 0.1, 0.02), 1.1)}), {away});
  EXPECT_FALSE(find(tracker.objects(1.1, {away}), "red_cube")->stale);
}

TEST(SceneTracker, AHeldObjectFollowsTheHandWhileItsMarkersAreHidden) {
  SceneTracker tracker = cube_and_table();
  const Vec3 cube(0.5, 0.1, 0.02);
  tracker.update(estimate_of(0.0, {seen("red_cube", cube, 0.0, 0.1)}),
                 {arm(cube + Vec3(0, 0, 0.005), 0.08)});
  // The fingers close on the cube (stopped at its width): it is held.
  const ArmState grasping = arm(cube + Vec3(0, 0, 0.005), 0.04);
  tracker.objects(0.5, {grasping});
  EXPECT_EQ(tracker.holding().at(""), "red_cube");
  // Lifted and turned with no observation of the cube: it moves with the hand.
  const ArmState lifted = arm(cube + Vec3(0.1, 0, 0.205), 0.04, 0.5);
  tracker.update(estimate_of(2.0, {}), {lifted});
  const ObjectState* red = find(tracker.objects(2.0, {lifted}), "red_cube");
  ASSERT_NE(red, nullptr);
  EXPECT_TRUE(red->held);
  EXPECT_FALSE(red->stale);  // two seconds unseen, but carried
  EXPECT_NEAR((red->position - (cube + Vec3(0.1, 0, 0.2))).norm(), 0.0, 1e-12);
  EXPECT_NEAR(red->psi, 0.6, 1e-12);  // the hand turned 0.5 rad; it was at 0.1
  // Released: it stays where the hand left it, fresh from the release on.
  const ArmState open = arm(lifted.position, 0.08, 0.5);
  const ObjectState* left = find(tracker.objects(2.2, {open}), "red_cube");
  EXPECT_FALSE(left->held);
  EXPECT_TRUE(tracker.holding().empty());
  EXPECT_NEAR((left->position - (cube + Vec3(0.1, 0, 0.2))).norm(), 0.0, 1e-12);
  EXPECT_FALSE(left->stale);
  EXPECT_TRUE(find(tracker.objects(3.0, {open}), "red_cube")->stale);
}

TEST(SceneTracker, APlacedObjectsYawIsAsSureAsTheViewThatPutItInTheHand) {
  // Pyramid seed 6: grasped as two cameras saw it, carried with one camera glimpsing it between
  // the fingers, put down; one camera's view of one side marker is no better after the release
  // than during the carry, and the yaw the hand brought stays.
  SceneTracker tracker = cube_and_table();
  const Vec3 cube(0.5, 0.1, 0.02);
  const ArmState at_cube = arm(cube + Vec3(0, 0, 0.005), 0.04);
  tracker.update(estimate_of(0.0, {seen("red_cube", cube, 0.0)}), {arm(at_cube.position, 0.08)});
  tracker.objects(0.1, {at_cube});
  ASSERT_EQ(tracker.holding().at(""), "red_cube");
  const Vec3 place(0.5, -0.1, 0.02);
  const ArmState carrying = arm(place + Vec3(0, 0, 0.005), 0.04);
  ObjectEstimate glimpse = seen("red_cube", place, 1.0, 0.08);
  glimpse.confidence = 0.39;
  glimpse.cameras = {"side"};
  tracker.update(estimate_of(1.0, {glimpse}), {carrying});
  ASSERT_TRUE(find(tracker.objects(1.0, {carrying}), "red_cube")->held);  // carried there
  const ArmState released = arm(carrying.position, 0.08);
  tracker.objects(1.05, {released});
  ASSERT_TRUE(tracker.holding().empty());
  glimpse.stamp = 1.1;
  tracker.update(estimate_of(1.1, {glimpse}), {released});
  const ObjectState* red = find(tracker.objects(1.1, {released}), "red_cube");
  ASSERT_LT((released.position - red->position).norm(), tracker.options().touch_radius_m);
  EXPECT_NEAR(red->psi, 0.0, 1e-12);
  EXPECT_NEAR((red->position - place).norm(), 0.0, 1e-12);  // where it is seen: taken
}

TEST(SceneTracker, WhileTheHandIsStillAtTheGraspAnObservationCorrectsThePlaceInIt) {
  SceneTracker tracker = cube_and_table();
  const Vec3 cube(0.5, 0.1, 0.02);
  const ArmState grasping = arm(cube, 0.04);
  tracker.update(estimate_of(0.0, {seen("red_cube", cube, 0.0)}), {grasping});
  tracker.objects(0.0, {grasping});
  ASSERT_EQ(tracker.holding().at(""), "red_cube");
  // The fingers closing moved it 5 mm: taken.
  tracker.update(estimate_of(0.1, {seen("red_cube", cube - Vec3(0, 0, 0.005), 0.1)}), {grasping});
  EXPECT_NEAR(find(tracker.objects(0.1, {grasping}), "red_cube")->position.z(), 0.015, 1e-12);
  // "Seen" 10 cm away (a bad fit of a half-hidden cube): more than a grasp slips; kept.
  tracker.update(estimate_of(0.2, {seen("red_cube", cube + Vec3(0.1, 0, 0), 0.2)}), {grasping});
  EXPECT_NEAR(find(tracker.objects(0.2, {grasping}), "red_cube")->position.x(), 0.5, 1e-12);
}

TEST(SceneTracker, AGraspOnAFrameCarriesItsObjectAndItsOtherFrames) {
  SceneTracker tracker({movable("pan", 0.2), movable("pan_handle_left", 0.03, "pan"),
                        movable("pan_handle_right", 0.03, "pan")});
  tracker.update(estimate_of(0.0, {seen("pan", Vec3(0, 0, 0), 0.0),
                                   seen("pan_handle_left", Vec3(-0.15, 0, 0.02), 0.0),
                                   seen("pan_handle_right", Vec3(0.15, 0, 0.02), 0.0)}),
                 {});
  ArmState left = arm(Vec3(-0.15, 0, 0.02), 0.03);
  left.name = "left";
  ArmState right = arm(Vec3(0.3, 0.3, 0.3), 0.08);
  right.name = "right";
  tracker.objects(0.1, {left, right});
  EXPECT_EQ(tracker.holding().at("left"), "pan");
  left.position += Vec3(0, 0, 0.1);
  const auto moved = tracker.objects(0.2, {left, right});
  for (const char* name : {"pan", "pan_handle_left", "pan_handle_right"}) {
    ASSERT_NE(find(moved, name), nullptr) << name;
    EXPECT_TRUE(find(moved, name)->held) << name;
  }
  EXPECT_NEAR(find(moved, "pan_handle_right")->position.z(), 0.12, 1e-12);
}

TEST(SceneTracker, AGripperClosedOnNothingOrFarFromEveryObjectHoldsNothing) {
  SceneTracker tracker = cube_and_table();
  tracker.update(estimate_of(0.0, {seen("red_cube", Vec3(0.5, 0.1, 0.02), 0.0)}), {});
  tracker.objects(0.1, {arm(Vec3(0.5, 0.1, 0.02), 0.0)});  // fully closed: empty
  EXPECT_TRUE(tracker.holding().empty());
  tracker.objects(0.2, {arm(Vec3(0.2, 0.1, 0.3), 0.04)});  // closed on something, far away
  EXPECT_TRUE(tracker.holding().empty());
}

TEST(SceneTracker, ALessSureEstimateThatJumpsIsDoubtedUntilItRepeatsNearAHand) {
  SceneTracker tracker = cube_and_table();
  const Vec3 cube(0.5, 0.1, 0.02);
  const ArmState away = arm(Vec3(0.3, 0, 0.4), 0.08), near = arm(cube + Vec3(0, 0, 0.08), 0.08);
  ASSERT_GT((away.position - cube).norm(), tracker.options().touch_radius_m);
  ASSERT_LT((near.position - cube).norm(), tracker.options().touch_radius_m);
  tracker.update(estimate_of(0.0, {seen("red_cube", cube, 0.0)}), {away});  // two cameras, 0.9
  ObjectEstimate wrong_face = seen("red_cube", cube + Vec3(0.012, 0, -0.018), 0.1);
  wrong_face.confidence = 0.39;
  wrong_face.cameras = {"front"};
  // No hand near it: nothing moved it, however often one camera says so.
  for (int k = 1; k <= 3 * tracker.options().doubt_frames; ++k) {
    wrong_face.stamp = 0.1 * k;
    tracker.update(estimate_of(wrong_face.stamp, {wrong_face}), {away});
    const ObjectState* red = find(tracker.objects(wrong_face.stamp, {away}), "red_cube");
    ASSERT_NEAR((red->position - cube).norm(), 0.0, 1e-12) << k;
    ASSERT_FALSE(red->stale) << k;  // something is seen there
  }
  // A hand near it may have moved it: taken once it repeats.
  double t = 2.0;
  for (int k = 1; k < tracker.options().doubt_frames; ++k, t += 0.1) {
    wrong_face.stamp = t;
    tracker.update(estimate_of(t, {wrong_face}), {near});
    EXPECT_NEAR((find(tracker.objects(t, {near}), "red_cube")->position - cube).norm(), 0.0, 1e-12);
  }
  wrong_face.stamp = t;
  tracker.update(estimate_of(t, {wrong_face}), {near});
  EXPECT_NEAR(find(tracker.objects(t, {near}), "red_cube")->position.z(), 0.002, 1e-12);
  // As sure as the track: taken at once, hand or not.
  ObjectEstimate both = seen("red_cube", cube + Vec3(0, 0.03, 0), 3.0);
  both.confidence = 0.39;
  tracker.update(estimate_of(3.0, {both}), {away});
  EXPECT_NEAR(find(tracker.objects(3.0, {away}), "red_cube")->position.y(), 0.13, 1e-12);
}

TEST(SceneTracker, ALessSureEstimateMovesNoObjectNoHandIsNearNorTurnsOneAHandIsNear) {
  SceneTracker tracker = cube_and_table(yaw_replaced());
  const Vec3 cube(0.5, 0.1, 0.02);
  const ArmState away = arm(Vec3(0.3, 0, 0.4), 0.08), near = arm(cube + Vec3(0, 0, 0.08), 0.08);
  ASSERT_GT((away.position - cube).norm(), tracker.options().touch_radius_m);
  ASSERT_LT((near.position - cube).norm(), tracker.options().touch_radius_m);
  tracker.update(estimate_of(0.0, {seen("red_cube", cube, 0.0)}), {away});  // two cameras, 0.9
  // One side marker of a cube covered by another (Stack seed 1, the base cube): 3 mm and 6 deg
  // off, well within a jump, frame after frame.
  const double yaw = 6.0 * M_PI / 180.0;
  ObjectEstimate side = seen("red_cube", cube + Vec3(0.003, 0, 0), 0.1, yaw);
  side.confidence = 0.39;
  side.cameras = {"side"};
  ASSERT_LT((side.position - cube).norm(), tracker.options().max_jump_m);
  for (int k = 1; k <= 3 * tracker.options().doubt_frames; ++k) {
    side.stamp = 0.1 * k;
    tracker.update(estimate_of(side.stamp, {side}), {away});
    const ObjectState* red = find(tracker.objects(side.stamp, {away}), "red_cube");
    ASSERT_NEAR((red->position - cube).norm(), 0.0, 1e-12) << k;
    ASSERT_NEAR(red->psi, 0.0, 1e-12) << k;
    ASSERT_FALSE(red->stale) << k;  // something is seen there
  }
  // A hand near it may have nudged it: where it is seen is taken at once (no jump to doubt),
  // its yaw only from a view as sure as the one the yaw came from.
  side.stamp = 2.0;
  tracker.update(estimate_of(2.0, {side}), {near});
  const ObjectState* red = find(tracker.objects(2.0, {near}), "red_cube");
  EXPECT_NEAR(red->position.x(), 0.503, 1e-12);
  EXPECT_NEAR(red->psi, 0.0, 1e-12);
  side.stamp = 2.1;
  tracker.update(estimate_of(2.1, {side}), {near});  // as sure as the position now, not the yaw
  EXPECT_NEAR(find(tracker.objects(2.1, {near}), "red_cube")->psi, 0.0, 1e-12);
  const ObjectEstimate both = seen("red_cube", cube + Vec3(0.004, 0, 0), 2.2, yaw);
  tracker.update(estimate_of(2.2, {both}), {near});
  red = find(tracker.objects(2.2, {near}), "red_cube");
  EXPECT_NEAR(red->psi, yaw, 1e-12);
  EXPECT_NEAR(red->position.x(), 0.504, 1e-12);
  // Views each a little less sure than the last (a cube being covered): the bar stays at the
  // surest view's, so those below it do not turn it, however near the last one taken.
  const double ratio = tracker.options().doubt_ratio;
  double confidence = both.confidence, t = 2.3, turned_to = yaw;
  int refused = 0;
  for (int k = 1; k <= 4; ++k, t += 0.1) {
    confidence *= (1.0 + ratio) / 2.0;  // each above ratio times the last
    ObjectEstimate covered = seen("red_cube", both.position, t, yaw + 0.01 * k);
    covered.confidence = confidence;
    tracker.update(estimate_of(t, {covered}), {near});
    if (confidence >= ratio * both.confidence)
      turned_to = covered.yaw;
    else
      ++refused;
    EXPECT_NEAR(find(tracker.objects(t, {near}), "red_cube")->psi, turned_to, 1e-12) << k;
  }
  EXPECT_GE(refused, 2);      // the premise: the chain ends below the bar ...
  EXPECT_GT(turned_to, yaw);  // ... and starts above it
}

TEST(SceneTracker, AnUnmovedObjectsYawIsTheMeanOfItsViewsAndStartsOverWhenItMoves) {
  SceneTracker tracker = cube_and_table();
  const Vec3 cube(0.5, 0.1, 0.02);
  const ArmState near = arm(cube + Vec3(0, 0, 0.08), 0.08);
  ASSERT_LT((near.position - cube).norm(), tracker.options().touch_radius_m);
  // Views as sure as each other, 3 deg either side of the truth (0), in turn.
  const double off = 3.0 * M_PI / 180.0;
  double t = 0.0, worst = 0.0;
  for (int k = 0; k < 20; ++k, t += 0.1) {
    const double yaw = k % 2 == 0 ? off : -off;
    tracker.update(estimate_of(t, {seen("red_cube", cube, t, yaw)}), {near});
    const ObjectState* red = find(tracker.objects(t, {near}), "red_cube");
    if (k >= 4) worst = std::max(worst, std::abs(red->psi));
    // The orientation turns with the yaw.
    const Eigen::Quaterniond q(red->orientation[3], red->orientation[0], red->orientation[1],
                               red->orientation[2]);
    EXPECT_NEAR(std::atan2(q.toRotationMatrix()(1, 0), q.toRotationMatrix()(0, 0)), red->psi, 1e-9);
  }
  EXPECT_LT(worst, 0.5 * off) << "the mean, not the newest view";
  EXPECT_GT(worst, 0.0) << "the newest view counts";
  // A cube turned by 10 deg is followed, to within 2 % in two seconds.
  const double turned = 10.0 * M_PI / 180.0;
  for (int k = 0; k < 20; ++k, t += 0.1)
    tracker.update(estimate_of(t, {seen("red_cube", cube, t, turned)}), {near});
  EXPECT_NEAR(find(tracker.objects(t - 0.1, {near}), "red_cube")->psi, turned, 0.02 * turned);
  // Unobserved for longer than the stale limit, it may have moved: the next view is taken as
  // it is.
  t += tracker.options().stale_after_s + 0.1;
  tracker.update(estimate_of(t, {seen("red_cube", cube, t, -off)}), {near});
  EXPECT_NEAR(find(tracker.objects(t, {near}), "red_cube")->psi, -off, 1e-12);
}

TEST(SceneTracker, WithNoHandNearAJumpAsSureAsTheEstimateIsTakenOnceItRepeats) {
  SceneTracker tracker = cube_and_table();
  const Vec3 cube(0.5, 0.1, 0.02);
  const ArmState away = arm(Vec3(0.3, 0, 0.4), 0.08);
  ASSERT_GT((away.position - cube).norm(), tracker.options().touch_radius_m);
  // One marker seen by one camera, then another reading of it 3.6 cm off (Stack seed 16: the
  // base cube while a cube is carried over it), as sure as the first.
  ObjectEstimate one = seen("red_cube", cube, 0.0);
  one.confidence = 0.39;
  one.cameras = {"front"};
  tracker.update(estimate_of(0.0, {one}), {away});
  ObjectEstimate other = one;
  other.position = cube + Vec3(0.0007, 0.0345, -0.0088);
  double t = 0.1;
  for (int k = 1; k < tracker.options().doubt_frames; ++k, t += 0.1) {
    other.stamp = t;
    tracker.update(estimate_of(t, {other}), {away});
    ASSERT_NEAR((find(tracker.objects(t, {away}), "red_cube")->position - cube).norm(), 0.0, 1e-12)
        << k;
  }
  other.stamp = t;
  tracker.update(estimate_of(t, {other}), {away});
  EXPECT_NEAR((find(tracker.objects(t, {away}), "red_cube")->position - other.position).norm(), 0.0,
              1e-12);
  // A surer view (both cameras) is taken at once.
  t += 0.1;
  tracker.update(estimate_of(t, {seen("red_cube", cube, t)}), {away});
  EXPECT_NEAR((find(tracker.objects(t, {away}), "red_cube")->position - cube).norm(), 0.0, 1e-12);
}

TEST(SceneTracker, NearAHandAJumpIsTakenOnlyOnceEstimatesInARowAgreeOnIt) {
  SceneTracker tracker = cube_and_table();
  const Vec3 cube(0.5, 0.1, 0.02);
  const ArmState near = arm(cube + Vec3(0, 0, 0.08), 0.08);
  tracker.update(estimate_of(0.0, {seen("red_cube", cube, 0.0)}), {near});
  auto red_at = [&](double t) { return find(tracker.objects(t, {near}), "red_cube")->position; };
  // As sure as the track (both cameras, 0.9), but a frame the passing hand skewed: 2 cm off for
  // one frame, then back; then off one way and the other, never twice in the same place.
  double t = 0.1;
  tracker.update(estimate_of(t, {seen("red_cube", cube + Vec3(0.02, 0, 0), t)}), {near});
  EXPECT_NEAR((red_at(t) - cube).norm(), 0.0, 1e-12);
  for (int k = 0; k < 3 * tracker.options().doubt_frames; ++k) {
    t += 0.1;
    const Vec3 skew(k % 2 ? 0.02 : -0.02, 0, 0);
    tracker.update(estimate_of(t, {seen("red_cube", cube + skew, t)}), {near});
    ASSERT_NEAR((red_at(t) - cube).norm(), 0.0, 1e-12) << k;
  }
  // Pushed 3 cm, and seen there (within noise) frame after frame: taken at the
  // doubt_frames-th.
  const Vec3 pushed = cube + Vec3(0, 0.03, 0);
  for (int k = 1; k <= tracker.options().doubt_frames; ++k) {
    t += 0.1;
    tracker.update(estimate_of(t, {seen("red_cube", pushed + Vec3(0.001 * k, 0, 0), t)}), {near});
    if (k < tracker.options().doubt_frames) {
      ASSERT_NEAR((red_at(t) - cube).norm(), 0.0, 1e-12) << k;
    }
  }
  EXPECT_NEAR((red_at(t) - pushed).norm(), 0.001 * tracker.options().doubt_frames, 1e-12);
}

// Objects described with their boxes, as the cell describes them: a 1 m table whose top is at
// z = 0, two 4 cm cubes and a pan (a container with its floor 5 mm above its frame).
SceneTracker described_cell() {
  auto boxed = [](DescribedObject d, const Vec3& centre, const Vec3& half) {
    d.state.geometry.box.centre = centre;
    d.state.geometry.box.half_extents = half;
    return d;
  };
  DescribedObject table =
      boxed(fixture("table", Vec3::Zero()), Vec3(0, 0, -0.02), Vec3(0.5, 0.5, 0.02));
  DescribedObject pan = boxed(movable("pan", 0.24), Vec3(0, 0, 0.025), Vec3(0.12, 0.12, 0.025));
  pan.state.geometry.floor_height = 0.005;
  return SceneTracker({table, boxed(movable("red_cube", 0.04), Vec3::Zero(), Vec3::Constant(0.02)),
                       boxed(movable("blue_cube", 0.04), Vec3::Zero(), Vec3::Constant(0.02)), pan,
                       boxed(movable("sponge", 0.09), Vec3::Zero(), Vec3(0.045, 0.03, 0.0175))});
}

TEST(SceneTracker, AnEstimateThatLeavesAFreeObjectFloatingOrSunkIsNeverTaken) {
  SceneTracker tracker = described_cell();
  const Vec3 cube(0.2, 0.1, 0.02);  // on the table
  const ArmState near = arm(cube + Vec3(0, 0, 0.08), 0.08);
  ASSERT_LT((near.position - cube).norm(), tracker.options().touch_radius_m);
  tracker.update(estimate_of(0.0, {seen("red_cube", cube, 0.0)}), {near});
  ASSERT_NE(find(tracker.objects(0.0, {near}), "red_cube"), nullptr);
  // One small marker read as another face: 2.8 cm high, then 1.8 cm into the table. Both
  // cameras and a high confidence do not make it so, nor does a hand near it, nor repetition.
  for (const double dz : {0.028, -0.018}) {
    for (int k = 1; k <= 3 * tracker.options().doubt_frames; ++k) {
      const double t = 0.1 * k + (dz > 0 ? 0.0 : 2.0);
      tracker.update(estimate_of(t, {seen("red_cube", cube + Vec3(-0.017, 0, dz), t)}), {near});
      const ObjectState* red = find(tracker.objects(t, {near}), "red_cube");
      ASSERT_NEAR((red->position - cube).norm(), 0.0, 1e-12) << dz << " " << k;
      ASSERT_FALSE(red->stale) << k;  // something is seen there
    }
  }
  // Resting on what holds it up, and put on it: the table (6 mm of estimate error), the other
  // cube, the pan's floor.
  tracker.update(estimate_of(4.0, {seen("blue_cube", Vec3(0.3, 0.1, 0.026), 4.0)}), {near});
  ASSERT_NE(find(tracker.objects(4.0, {near}), "blue_cube"), nullptr);
  EXPECT_NEAR(find(tracker.objects(4.0, {near}), "blue_cube")->position.z(), 0.02, 1e-12);
  const Vec3 on_blue(0.305, 0.1, 0.06);  // on the blue cube's top, seen 4 mm lower
  tracker.update(estimate_of(4.1, {seen("red_cube", on_blue - Vec3(0, 0, 0.004), 4.1)}), {near});
  EXPECT_NEAR((find(tracker.objects(4.1, {near}), "red_cube")->position - on_blue).norm(), 0.0,
              1e-12);
  const Vec3 pan(-0.2, 0, 0.0), in_pan(-0.2, 0.02, 0.005 + 0.0175);
  tracker.update(estimate_of(4.2, {seen("pan", pan, 4.2), seen("sponge", in_pan, 4.2)}), {near});
  EXPECT_NEAR((find(tracker.objects(4.2, {near}), "sponge")->position - in_pan).norm(), 0.0, 1e-12);
  // Not over the other cube: floating beside it.
  tracker.update(estimate_of(4.3, {seen("red_cube", Vec3(0.4, 0.1, 0.06), 4.3)}), {near});
  EXPECT_NEAR((find(tracker.objects(4.3, {near}), "red_cube")->position - on_blue).norm(), 0.0,
              1e-12);
}

TEST(SceneTracker, APartialViewMovesNoObjectSeenBeforeNorCorrectsAHeldOne) {
  SceneTracker tracker = described_cell();
  const Vec3 sponge(0.2, -0.1, 0.0175);
  ObjectEstimate partial = seen("sponge", sponge + Vec3(0, 0.01, 0), 0.0);
  partial.partial = true;
  // Never seen: a partial view is all there is, and it is taken.
  tracker.update(estimate_of(0.0, {partial}), {arm(Vec3(0.3, 0, 0.4), 0.08)});
  ASSERT_NEAR((find(tracker.objects(0.0, {}), "sponge")->position - partial.position).norm(), 0.0,
              1e-12);
  tracker.update(estimate_of(0.1, {seen("sponge", sponge, 0.1)}), {});
  ASSERT_NEAR((find(tracker.objects(0.1, {}), "sponge")->position - sponge).norm(), 0.0, 1e-12);
  // The hand over it hides a part: the fit of the rest slides 2.3 cm along it, in full
  // confidence and both cameras. Not taken; the object is not stale either.
  const ArmState over = arm(sponge + Vec3(0, 0, 0.05), 0.08);
  partial.position = sponge + Vec3(0, -0.023, 0);
  for (int k = 1; k <= 3 * tracker.options().doubt_frames; ++k) {
    const double t = 0.1 + 0.1 * k;
    partial.stamp = t;
    tracker.update(estimate_of(t, {partial}), {over});
    const ObjectState* s = find(tracker.objects(t, {over}), "sponge");
    ASSERT_NEAR((s->position - sponge).norm(), 0.0, 1e-12) << k;
    ASSERT_FALSE(s->stale) << k;
  }
}

TEST(SceneTracker, AHeldObjectStaysWhereTheGraspPutItInTheHandWhateverIsSeen) {
  SceneTracker tracker = described_cell();
  const Vec3 cube(0.2, 0.1, 0.02);
  tracker.update(estimate_of(0.0, {seen("red_cube", cube, 0.0)}), {});
  const ArmState grasp = arm(cube + Vec3(0, 0, 0.004), 0.04);
  tracker.objects(0.1, {grasp});
  ASSERT_EQ(tracker.holding().at(""), "red_cube");
  // Carried up 10 cm: seen 1.5 cm higher in the hand, by both cameras, as sure as ever, frame
  // after frame (a marker read as the face above it). The hand is where the cube is.
  const ArmState lifted = arm(grasp.position + Vec3(0, 0, 0.1), 0.04);
  for (int k = 1; k <= 10; ++k) {
    const double t = 0.1 + 0.1 * k;
    tracker.update(estimate_of(t, {seen("red_cube", cube + Vec3(0, 0, 0.115), t)}), {lifted});
    const ObjectState* red = find(tracker.objects(t, {lifted}), "red_cube");
    ASSERT_TRUE(red->held);
    ASSERT_NEAR((red->position - (cube + Vec3(0, 0, 0.1))).norm(), 0.0, 1e-12) << k;
    EXPECT_EQ(red->cameras, (std::vector<std::string>{"front", "side"}));  // it was seen
  }
}

}  // namespace
}  // namespace narrate::perception
