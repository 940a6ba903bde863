// Fusion: cubes from several faces and both cameras, with a wrong marker rejected; objects
// without markers over both cameras, a disagreeing view left out; yaw conventions.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "narrate/core/error.hpp"
#include "narrate/perception/scene_estimator.hpp"
#include "sim_views.hpp"

namespace narrate::perception {
namespace {

constexpr double kPi = std::numbers::pi;

// A task scene seen by both cameras (true poses), with the estimator that observed it.
struct Observed {
  explicit Observed(sim::Task task, std::uint64_t seed, std::uint64_t noise_seed = 1)
      : view(testing::view_of(sim::make_scene(task, seed), noise_seed)),
        estimator(testing::estimator_for(view)) {
    for (const auto& f : view.frames) observations.push_back(estimator.observe(f));
  }
  testing::View view;
  SceneEstimator estimator;
  std::vector<FrameObservations> observations;
};

TEST(CubeFusion, FramesObservedTogetherGiveWhatEachGivesAloneAndABadOneIsLeftOut) {
  const testing::View v = testing::view_of(sim::make_scene(sim::Task::Stack, 5));
  SceneEstimator alone = testing::estimator_for(v), together = testing::estimator_for(v);
  std::vector<CameraFrame> frames = v.frames;
  CameraFrame bad = frames[0];
  bad.color.width = 320;  // does not match its camera info
  frames.insert(frames.begin() + 1, bad);
  const std::vector<FrameObservations> seen = together.observe_all(frames);
  ASSERT_EQ(seen.size(), v.frames.size());
  EXPECT_EQ(together.stats().rejected_frames, 1);
  EXPECT_THAT(together.stats().last_rejection, ::testing::HasSubstr("front"));
  for (std::size_t i = 0; i < v.frames.size(); ++i) {
    const FrameObservations one = alone.observe(v.frames[i]);
    EXPECT_EQ(seen[i].camera, one.camera);
    ASSERT_EQ(seen[i].markers.size(), one.markers.size()) << one.camera;
    for (std::size_t k = 0; k < one.markers.size(); ++k)
      EXPECT_TRUE(
          seen[i].markers[k].world_from_object.isApprox(one.markers[k].world_from_object, 0.0));
    ASSERT_EQ(seen[i].clusters.size(), one.clusters.size()) << one.camera;
    for (std::size_t k = 0; k < one.clusters.size(); ++k)
      EXPECT_EQ(seen[i].clusters[k].position, one.clusters[k].position);
  }
  // Clusters from other depth (the robot filtered out) than the markers' faces: one per frame.
  EXPECT_THROW(together.observe_all(v.frames, {v.frames[0]}), InputError);
  std::vector<CameraFrame> emptied = v.frames;
  for (auto& f : emptied) std::fill(f.depth.data.begin(), f.depth.data.end(), 0);
  const auto no_clusters = together.observe_all(v.frames, emptied);
  ASSERT_EQ(no_clusters.size(), v.frames.size());
  for (const auto& o : no_clusters) {
    EXPECT_TRUE(o.clusters.empty()) << o.camera;
    EXPECT_FALSE(o.markers.empty()) << o.camera;  // the markers kept their faces' depth
    EXPECT_FALSE(o.markers[0].face_points.empty()) << o.camera;
  }
}

TEST(CubeFusion, EveryCubeFromSeveralFacesAndBothCamerasWithinTwoMillimetres) {
  const Observed o(sim::Task::Pyramid, 3);
  const SceneEstimate est = o.estimator.fuse(o.observations);
  for (const char* name : {"blue_cube", "red_cube", "green_cube", "orange_cube"}) {
    const ObjectEstimate* c = est.find(name);
    ASSERT_NE(c, nullptr) << name;
    const sim::ObjectSpec& truth = *o.view.scene.object(name);
    EXPECT_LT((c->position - truth.pose.position).norm(), 0.002) << name;
    EXPECT_LT(yaw_error(c->yaw, truth.pose.yaw(), 4), 2.0 * kPi / 180) << name;
    EXPECT_EQ(c->source, EstimateSource::Markers);
    EXPECT_EQ(c->symmetry, 4);
    EXPECT_GE(c->used, 2) << name;
    EXPECT_EQ(c->cameras, (std::vector<std::string>{"front", "side"})) << name;
    EXPECT_GT(c->confidence, 0.5);
    EXPECT_DOUBLE_EQ(c->stamp, 0.5);
  }
}

TEST(CubeFusion, AMarkerFarOffTheFirstGuessDoesNotLoseTheCube) {
  // L, seed 31: the blue cube shows two markers to the front camera and one to the side camera
  // that reprojects 9 px off the best single-marker hypothesis; a fit on all three at once
  // was pulled off every one of them, and the cube was lost.
  const Observed o(sim::Task::L, 31, 31);
  const SceneEstimate est = o.estimator.fuse(o.observations);
  const ObjectEstimate* c = est.find("blue_cube");
  ASSERT_NE(c, nullptr);
  const sim::ObjectSpec& truth = *o.view.scene.object("blue_cube");
  EXPECT_LT((c->position - truth.pose.position).norm(), 0.002);
  EXPECT_LT(yaw_error(c->yaw, truth.pose.yaw(), 4), 2.0 * kPi / 180);
  EXPECT_GE(c->used, 2);
}

TEST(CubeFusion, ACubeOneCameraSeesThroughTwoSmallMarkersHasItsYawWithinTwoDegrees) {
  // Stack, seed 17: the side camera does not see the blue cube; the front camera sees two of its
  // markers, about 20 px wide. A corner refinement window reaching past their border biased
  // the corners and the yaw was 3.9 deg off.
  const Observed o(sim::Task::Stack, 17, 17);
  const SceneEstimate est = o.estimator.fuse(o.observations);
  const ObjectEstimate* c = est.find("blue_cube");
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(c->cameras, std::vector<std::string>{"front"});  // the premise
  const sim::ObjectSpec& truth = *o.view.scene.object("blue_cube");
  EXPECT_LT(yaw_error(c->yaw, truth.pose.yaw(), 4), 2.0 * kPi / 180);
  EXPECT_LT((c->position - truth.pose.position).norm(), 0.002);
}

TEST(CubeFusion, AMarkerThatDisagreesIsRejectedAsAnOutlier) {
  Observed o(sim::Task::Stack, 2);
  const SceneEstimate first = o.estimator.fuse(o.observations);
  ASSERT_NE(first.find("green_cube"), nullptr);
  const ObjectEstimate before = *first.find("green_cube");
  // A second, wrong sighting of the green cube's marker: the same corners 14 px to the right
  // (a reflection, a misdetection), with the pose PnP gives for them.
  FrameObservations& front = o.observations.front();
  const MarkerObservation* green = nullptr;
  for (const auto& m : front.markers)
    if (m.entry.object == "green_cube") green = &m;
  ASSERT_NE(green, nullptr);
  MarkerObservation wrong = *green;
  for (auto& c : wrong.corners.corners) c.x() += 14.0;
  const auto pose = square_marker_pose(wrong.corners, o.view.scene.camera("front").intrinsics,
                                       wrong.entry.marker_length);
  ASSERT_TRUE(pose.has_value());
  wrong.pose = *pose;
  wrong.world_from_object = o.view.scene.camera("front").world_from_camera *
                            pose->camera_from_marker *
                            object_from_marker(Face::PlusX, wrong.entry.edge).inverse();
  wrong.face_points.clear();
  front.markers.push_back(wrong);
  const SceneEstimate second = o.estimator.fuse(o.observations);
  ASSERT_NE(second.find("green_cube"), nullptr);
  const ObjectEstimate after = *second.find("green_cube");
  EXPECT_EQ(after.rejected, before.rejected + 1);
  EXPECT_EQ(after.used, before.used);
  const auto truth = o.view.scene.object("green_cube")->pose.position;
  EXPECT_LT((after.position - truth).norm(), 0.002);
  EXPECT_LT((after.position - before.position).norm(), 1e-6);
}

TEST(DepthFusion, TwoViewsThatDisagreeKeepTheOneWithMorePoints) {
  Observed o(sim::Task::Clean, 2);
  const auto truth = o.view.scene.object("sponge")->pose.position;
  // The side camera's sponge moved 4 cm and thinned out: the front view is kept alone.
  for (auto& c : o.observations.back().clusters)
    if (c.object == "sponge") {
      c.position.x() += 0.04;
      c.points.resize(c.points.size() / 4);
    }
  const SceneEstimate est = o.estimator.fuse(o.observations);
  ASSERT_NE(est.find("sponge"), nullptr);
  const ObjectEstimate s = *est.find("sponge");
  EXPECT_EQ(s.used, 1);
  EXPECT_EQ(s.rejected, 1);
  EXPECT_EQ(s.cameras, (std::vector<std::string>{"front"}));
  EXPECT_LT((s.position - truth).norm(), 0.004);
}

TEST(SceneEstimate, ListsFixturesFromTheCellDescriptionAndReadsAsASceneState) {
  const Observed o(sim::Task::CookSteak, 1);
  const SceneEstimate est = o.estimator.fuse(o.observations);
  const ObjectEstimate* burner = est.find("stove_burner");
  ASSERT_NE(burner, nullptr);
  EXPECT_EQ(burner->source, EstimateSource::CellDescription);
  EXPECT_TRUE(burner->cameras.empty());
  // The pan's handles come with it, from its model's frames.
  EXPECT_NE(est.find("pan_handle_left"), nullptr);
  const SceneState s = est.to_scene_state();
  EXPECT_EQ(s.objects.size(), est.objects.size());
  const ObjectState* pan = s.object("pan");
  ASSERT_NE(pan, nullptr);
  EXPECT_DOUBLE_EQ(pan->psi, est.find("pan")->yaw);
  EXPECT_DOUBLE_EQ(pan->size, 0.24);
  EXPECT_DOUBLE_EQ(s.t, 0.5);
}

TEST(Yaw, WrapsToTheSymmetryAndComparesModuloIt) {
  EXPECT_NEAR(wrap_yaw(kPi / 2 + 0.1, 4), 0.1, 1e-12);
  EXPECT_NEAR(wrap_yaw(-kPi / 4 - 0.05, 4), kPi / 4 - 0.05, 1e-12);
  EXPECT_NEAR(wrap_yaw(3.0, 1), 3.0, 1e-12);
  EXPECT_NEAR(wrap_yaw(3.0, 2), 3.0 - kPi, 1e-12);
  EXPECT_NEAR(yaw_error(0.01, kPi - 0.01, 2), 0.02, 1e-12);
  EXPECT_NEAR(yaw_error(0.01, kPi - 0.01, 1), kPi - 0.02, 1e-12);
}

TEST(Yaw, ACubeLyingOnASideFaceHasTheYawOfItsAxisNearestTheVertical) {
  const double yaw = 10.0 * kPi / 180;
  const Eigen::Matrix3d about_z = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix();
  EXPECT_NEAR(cube_yaw(about_z), yaw, 1e-12);
  // Rolled onto a side face, about its x or its y axis: its own z is horizontal.
  const std::vector<Eigen::Vector3d> axes = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()};
  for (const Eigen::Vector3d& axis : axes) {
    const Eigen::Matrix3d rolled = about_z * Eigen::AngleAxisd(kPi / 2, axis).matrix();
    ASSERT_LT(std::abs(rolled(2, 2)), 1e-12);  // the premise: its z lies flat
    EXPECT_NEAR(yaw_error(cube_yaw(rolled), yaw, 4), 0.0, 1e-12) << axis.transpose();
  }
  // Upside down: the same yaw, modulo the quarter turn.
  const Eigen::Matrix3d flipped =
      about_z * Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).matrix();
  EXPECT_NEAR(yaw_error(cube_yaw(flipped), yaw, 4), 0.0, 1e-12);
}

}  // namespace
}  // namespace narrate::perception
