// Objects without markers from depth: the table plane, clusters classified by colour and size,
// the fitted frames against the truth; fixtures left out; cubes are not mistaken for them.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "narrate/perception/scene_estimator.hpp"
#include "sim_views.hpp"

namespace narrate::perception {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Case {
  sim::Task task;
  std::uint64_t seed;
  std::vector<std::string> objects;
  std::uint64_t noise_seed = 1;
};

class Clusters : public ::testing::TestWithParam<Case> {};

TEST_P(Clusters, EachCameraClassifiesEveryObjectAndFitsItsFrame) {
  const Case& c = GetParam();
  const auto v = testing::view_of(sim::make_scene(c.task, c.seed), c.noise_seed);
  SceneEstimator e = testing::estimator_for(v);
  std::vector<FrameObservations> obs;
  std::vector<std::string> classes;  // what the cameras classified, both together
  for (const auto& f : v.frames) {
    obs.push_back(e.observe(f));
    const FrameObservations& o = obs.back();
    ASSERT_TRUE(o.table_plane.has_value()) << f.camera;
    EXPECT_GT(o.table_plane->z(), 0.999) << f.camera;         // level
    EXPECT_NEAR(o.table_plane->w(), 0.0, 0.003) << f.camera;  // at z = 0
    EXPECT_TRUE(o.calibration_warning.empty()) << o.calibration_warning;
    for (const auto& cl : o.clusters) {
      EXPECT_THAT(c.objects, ::testing::Contains(cl.object)) << f.camera;
      classes.push_back(cl.object);
    }
  }
  // Every object by both cameras but one: Cook Steak's steak lies behind the pan's far handle
  // for the side camera, which sees a sliver of it (too few points to fit).
  EXPECT_GE(classes.size(), 2 * c.objects.size() - 1);
  const SceneEstimate est = e.fuse(obs);
  for (const auto& name : c.objects) {
    const ObjectEstimate* o = est.find(name);
    ASSERT_NE(o, nullptr) << name;
    const sim::ObjectSpec& truth = *v.scene.object(name);
    EXPECT_EQ(o->source, EstimateSource::Depth);
    EXPECT_LT((o->position - truth.pose.position).norm(), 0.003) << name;
    // Every object's yaw is seen: a pan's from its handles, which a camera may see only in
    // part (the handle cut off from the wall by missing depth along the rim's edge).
    EXPECT_TRUE(o->yaw_observed) << name;
    EXPECT_LT(yaw_error(o->yaw, truth.pose.yaw(), o->symmetry), 2.0 * kDeg) << name;
    EXPECT_FALSE(o->cameras.empty()) << name;
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, Clusters,
                         ::testing::Values(Case{sim::Task::Clean, 3, {"pan", "sponge"}},
                                           Case{sim::Task::MoveWet, 1, {"sponge", "pan"}},
                                           Case{sim::Task::MoveWet, 2, {"sponge", "pan"}},
                                           Case{sim::Task::MoveWet, 3, {"sponge", "pan"}},
                                           Case{sim::Task::CookSteak, 3, {"pan", "steak"}},
                                           // The front camera sees a short piece of the pan's
                                           // handle at the image border, wider than long (with
                                           // most noise seeds missing depth along the rim cuts
                                           // it off from the pan: its yaw is not seen).
                                           Case{sim::Task::MoveWet, 36, {"sponge", "pan"}, 7}),
                         [](const auto& info) {
                           return sim::task_name(info.param.task) + "_" +
                                  std::to_string(info.param.seed);
                         });

TEST(Clusters, CubesAndRobotsAreNotTakenForObjectsWithoutMarkers) {
  const auto v = testing::view_of(sim::make_scene(sim::Task::L, 2));
  SceneEstimator e = testing::estimator_for(v);
  for (const auto& f : v.frames) EXPECT_THAT(e.observe(f).clusters, ::testing::IsEmpty());
}

TEST(Clusters, AFixtureIsLeftOutOfTheCloudsAndListedFromTheCell) {
  // Cook Steak's stove is as large and as dark as the pan: only its box from the cell
  // description keeps it from being classified as one.
  const auto v = testing::view_of(sim::make_scene(sim::Task::CookSteak, 2));
  CellDescription without_fixtures = v.cell;
  without_fixtures.fixtures.clear();
  SceneEstimator blind(without_fixtures);
  SceneEstimator e = testing::estimator_for(v);
  for (const auto& f : v.frames) blind.add_camera(testing::true_calibration(v.scene, f.camera));
  std::size_t points_without = 0, points_with = 0;
  int pans_with = 0;
  for (const auto& f : v.frames) {
    for (const auto& c : blind.observe(f).clusters)
      if (c.object == "pan") points_without += c.points.size();
    for (const auto& c : e.observe(f).clusters)
      if (c.object == "pan") {
        points_with += c.points.size();
        ++pans_with;
      }
  }
  EXPECT_EQ(pans_with, 2);  // one per camera
  // Without its box the stove's plate is taken for (a part of) the pan.
  EXPECT_GT(points_without, points_with + points_with / 3);
  const SceneEstimate est = e.fuse({});
  ASSERT_NE(est.find("stove"), nullptr);
  EXPECT_EQ(est.find("stove")->source, EstimateSource::CellDescription);
}

TEST(Clusters, APanOnTheStoveIsMeasuredFromTheStovesTop) {
  // Cook Steak after the arms put the pan on the burner: it stands 3.5 cm above the table, which
  // makes it too tall for a pan measured from the table.
  sim::SceneSpec scene = sim::make_scene(sim::Task::CookSteak, 2);
  const sim::ObjectSpec* stove = scene.object("stove");
  ASSERT_NE(stove, nullptr);
  ASSERT_FALSE(stove->frames.empty());
  const sim::Pose burner = stove->pose * stove->frames.front().pose;
  ASSERT_GT(burner.position.z(), 0.03);
  for (auto& o : scene.objects)
    if (o.name == "pan") o.pose.position = burner.position;
  const auto v = testing::view_of(scene);
  SceneEstimator e = testing::estimator_for(v);
  std::vector<FrameObservations> obs;
  for (const auto& f : v.frames) obs.push_back(e.observe(f));
  const ObjectEstimate* pan = e.fuse(obs).find("pan");
  ASSERT_NE(pan, nullptr);
  EXPECT_LT((pan->position - burner.position).norm(), 0.003);
  EXPECT_TRUE(pan->yaw_observed);
}

TEST(Clusters, APartOfABlockInViewIsAPartialViewAndAFullViewWins) {
  auto v = testing::view_of(sim::make_scene(sim::Task::Clean, 1));
  const sim::ObjectSpec& truth = *v.scene.object("sponge");
  // Something the self-filter took out (a hand over it) hides one half of the sponge's image in
  // a camera: no depth there.
  auto hide_half = [&](CameraFrame& f) {
    const sim::Camera& cam = v.scene.camera(f.camera);
    const Eigen::Vector3d p = cam.world_from_camera.inverse() * truth.pose.position;
    const int u = static_cast<int>(cam.intrinsics.fx * p.x() / p.z() + cam.intrinsics.cx);
    const int c = static_cast<int>(cam.intrinsics.fy * p.y() / p.z() + cam.intrinsics.cy);
    for (int y = std::max(0, c - 60); y < std::min(f.depth.height, c + 60); ++y)
      for (int x = u; x < std::min(f.depth.width, u + 60); ++x)
        f.depth.data[static_cast<std::size_t>(y) * f.depth.width + x] = 0;
  };
  SceneEstimator e = testing::estimator_for(v);
  auto sponge_of = [](const FrameObservations& o) -> const ClusterObservation* {
    for (const auto& c : o.clusters)
      if (c.object == "sponge") return &c;
    return nullptr;
  };
  CameraFrame front = v.frames[0];
  ASSERT_EQ(front.camera, "front");
  hide_half(front);
  const std::vector<FrameObservations> obs{e.observe(front), e.observe(v.frames[1])};
  ASSERT_NE(sponge_of(obs[0]), nullptr);
  ASSERT_NE(sponge_of(obs[1]), nullptr);
  EXPECT_TRUE(sponge_of(obs[0])->partial);
  EXPECT_FALSE(sponge_of(obs[1])->partial);
  const ObjectEstimate* full = e.fuse(obs).find("sponge");
  ASSERT_NE(full, nullptr);
  EXPECT_FALSE(full->partial);
  EXPECT_EQ(full->cameras, std::vector<std::string>{"side"});
  EXPECT_LT((full->position - truth.pose.position).norm(), 0.003);
  // Hidden so in both: the estimate says it is partial.
  CameraFrame side = v.frames[1];
  hide_half(side);
  const ObjectEstimate* half = e.fuse({obs[0], e.observe(side)}).find("sponge");
  ASSERT_NE(half, nullptr);
  EXPECT_TRUE(half->partial);
}

TEST(Clusters, ACameraThatMovedSinceItsCalibrationIsFlagged) {
  const auto v = testing::view_of(sim::make_scene(sim::Task::Clean, 1));
  CameraCalibration moved = testing::true_calibration(v.scene, "front");
  moved.world_from_camera.translation().z() += 0.03;  // the stand was raised 3 cm
  SceneEstimator e(v.cell);
  e.add_camera(moved);
  const FrameObservations o = e.observe(v.frames.front());
  EXPECT_THAT(o.calibration_warning, ::testing::HasSubstr("camera 'front' sees the table at z ="));
  EXPECT_EQ(e.stats().calibration_warnings, 1);
}

}  // namespace
}  // namespace narrate::perception
