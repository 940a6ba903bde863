// ArUco markers on rendered, noisy frames: the right ids, corners where the truth projects,
// square-marker PnP poses; the marker map (parsing, agreement with the scenes); unknown ids.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

#include "narrate/core/error.hpp"
#include "narrate/perception/marker_map.hpp"
#include "narrate/perception/markers.hpp"
#include "sim_views.hpp"

namespace narrate::perception {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;

// The smallest RMS distance, px, between a detection's corners and the projection of a face of
// the cube (any face, any quarter turn): how far the detector is from the truth.
double best_face_match(const MarkerCorners& m, const sim::ObjectSpec& cube,
                       const PinholeCamera& camera, double marker_length) {
  double best = 1e9;
  const Eigen::Isometry3d w = cube.pose.isometry();
  for (Face f : {Face::PlusX, Face::MinusX, Face::PlusY, Face::MinusY, Face::PlusZ, Face::MinusZ})
    for (int shift = 0; shift < 4; ++shift) {
      const auto model = marker_corner_points(marker_length);
      double sum = 0.0;
      bool visible = true;
      for (int c = 0; c < 4; ++c) {
        const auto px =
            camera.project(w * object_from_marker(f, cube.size) * model[(c + shift) % 4]);
        if (!px) visible = false;
        if (px) sum += (*px - m.corners[c]).squaredNorm();
      }
      if (visible) best = std::min(best, std::sqrt(sum / 4));
    }
  return best;
}

TEST(Markers, EveryCubeIsFoundWithItsIdAndCornersWhereTheTruthProjects) {
  const auto v = testing::view_of(sim::make_scene(sim::Task::Stack, 1));
  const MarkerDetector detector;
  for (const CameraFrame& f : v.frames) {
    const auto found = detector.detect(f.color);
    std::set<int> ids;
    for (const auto& m : found) {
      ids.insert(m.id);
      const MarkerEntry* e = default_marker_map().find(m.id);
      ASSERT_NE(e, nullptr) << f.camera << ": id " << m.id << " is not a cube's";
      const sim::ObjectSpec* cube = v.scene.object(e->object);
      ASSERT_NE(cube, nullptr);
      EXPECT_LT(best_face_match(m, *cube, v.scene.camera(f.camera), e->marker_length), 1.5)
          << f.camera << " id " << m.id;
    }
    EXPECT_EQ(ids, (std::set<int>{1, 2, 3, 4})) << f.camera;
  }
}

TEST(Markers, ASquareMarkersPoseByPnpIsTheTruth) {
  // One 6 cm marker tile on the table, 0.55 m from a camera looking down at 50 degrees.
  sim::MarkerTile tile;
  tile.id = 7;
  tile.edge = 0.06 / sim::marker_side_fraction();
  tile.pose =
      sim::Pose{sim::Vec3(0.1, 0.05, 0.002), sim::Quat(Eigen::AngleAxisd(0.4, sim::Vec3::UnitZ()))};
  sim::SceneSpec scene = sim::make_scene(sim::Task::Stack, 1);
  scene.objects = {sim::marker_board("tile", {tile})};
  const sim::Camera cam =
      sim::Camera::look_at("front", scene.camera("front").intrinsics, sim::Vec3(0.45, 0.05, 0.42),
                           sim::Vec3(0.1, 0.05, 0));
  const sim::World world = sim::build_world(scene);
  const CameraFrame f = capture(sim::Renderer(), world.visuals(), cam, 3, 0);
  const auto found = MarkerDetector().detect(f.color);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].id, 7);
  const auto pose = square_marker_pose(found[0], cam.intrinsics, 0.06);
  ASSERT_TRUE(pose.has_value());
  const Eigen::Isometry3d world_from_marker = cam.world_from_camera * pose->camera_from_marker;
  EXPECT_LT((world_from_marker.translation() - tile.pose.position).norm(), 0.003);
  const double angle =
      Eigen::AngleAxisd(world_from_marker.linear().transpose() * tile.pose.isometry().linear())
          .angle();
  EXPECT_LT(angle, 2.0 * kDeg);
  EXPECT_LT(pose->reprojection_px, 0.5);
}

TEST(MarkerMap, TheDefaultMapNamesTheFourCubesAndAgreesWithEveryScene) {
  const MarkerMap& map = default_marker_map();
  EXPECT_EQ(map.objects(),
            (std::vector<std::string>{"blue_cube", "red_cube", "green_cube", "orange_cube"}));
  ASSERT_NE(map.find(2), nullptr);
  EXPECT_EQ(map.find(2)->object, "red_cube");
  EXPECT_EQ(map.find(9), nullptr);
  for (sim::Task t : {sim::Task::Stack, sim::Task::Pyramid, sim::Task::L})
    EXPECT_THAT(marker_map_mismatches(sim::make_scene(t, 4), map), ::testing::IsEmpty());
}

TEST(MarkerMap, AMapThatDisagreesWithTheSceneIsReported) {
  const MarkerMap wrong = parse_marker_map(R"(dictionary: DICT_4X4_50
markers:
  - {id: 1, object: blue_cube, face: any, marker_length: 0.0264, edge: 0.04}
  - {id: 2, object: green_cube, face: any, marker_length: 0.0264, edge: 0.04}
  - {id: 3, object: red_cube, face: any, marker_length: 0.03, edge: 0.04}
)",
                                           "wrong.yaml");
  const auto problems = marker_map_mismatches(sim::make_scene(sim::Task::Stack, 1), wrong);
  EXPECT_THAT(problems, ::testing::Contains(
                            HasSubstr("marker 2 is on red_cube but the map says green_cube")));
  EXPECT_THAT(problems,
              ::testing::Contains(HasSubstr("orange_cube carries marker 4, which the map lacks")));
  EXPECT_THAT(problems, ::testing::Contains(HasSubstr("marker 3 on green_cube: printed")));
}

TEST(MarkerMap, ParseErrorsNameTheLineAndKey) {
  auto error = [](const std::string& text) {
    try {
      parse_marker_map(text, "map.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(error("dictionary: DICT_4X4_50\nmarkers:\n  - {id: 50, object: a, face: any, "
                    "marker_length: 0.02, edge: 0.04}\n"),
              HasSubstr("markers[0].id: 50 is not in DICT_4X4_50"));
  EXPECT_THAT(error("dictionary: DICT_4X4_50\nmarkers:\n  - {id: 1, object: a, face: top, "
                    "marker_length: 0.02, edge: 0.04}\n"),
              HasSubstr("map.yaml:3: face: \"top\" is not one of"));
  EXPECT_THAT(error("dictionary: DICT_4X4_50\nmarkers:\n  - {id: 1, object: a, face: any, "
                    "marker_length: 0.02, edge: 0.04, colour: red}\n"),
              HasSubstr("unknown key \"colour\""));
  EXPECT_THAT(error("dictionary: DICT_4X4_50\nmarkers:\n"
                    "  - {id: 1, object: a, face: any, marker_length: 0.02, edge: 0.04}\n"
                    "  - {id: 1, object: b, face: any, marker_length: 0.02, edge: 0.04}\n"),
              HasSubstr("markers[1].id: 1 appears twice"));
  EXPECT_THAT(error("dictionary: DICT_6X6_250\nmarkers: []\n"), HasSubstr("only DICT_4X4_50"));
}

TEST(MarkerMap, AFacesMarkerFrameSitsOnTheFaceWithItsUpAlongTheCubesZ) {
  const Eigen::Isometry3d side = object_from_marker(Face::PlusX, 0.04);
  EXPECT_TRUE(side.translation().isApprox(Eigen::Vector3d(0.02, 0, 0)));
  EXPECT_TRUE(side.linear().col(2).isApprox(Eigen::Vector3d::UnitX()));  // out of the face
  EXPECT_TRUE(side.linear().col(1).isApprox(Eigen::Vector3d::UnitZ()));  // up
  const Eigen::Isometry3d top = object_from_marker(Face::PlusZ, 0.04);
  EXPECT_TRUE(top.linear().col(1).isApprox(Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(top.linear().determinant(), 1.0, 1e-12);
}

TEST(SceneEstimator, AnUnknownMarkerIsIgnoredAndCounted) {
  sim::SceneSpec scene = sim::make_scene(sim::Task::Stack, 1);
  // A fifth cube whose marker (id 7) the map does not know.
  sim::ObjectSpec stray = *scene.object("red_cube");
  stray.name = "purple_cube";
  stray.parts.front().appearance.marker_id = 7;
  stray.pose.position = sim::Vec3(0.08, 0.0, 0.02);
  scene.objects.push_back(stray);
  const auto v = testing::view_of(scene);
  SceneEstimator e = testing::estimator_for(v);
  std::vector<FrameObservations> obs;
  for (const auto& f : v.frames) obs.push_back(e.observe(f));
  const SceneEstimate est = e.fuse(obs);
  EXPECT_GE(est.unknown_markers, 2);  // both cameras see it
  EXPECT_EQ(e.stats().unknown_markers, est.unknown_markers);
  EXPECT_EQ(est.find("purple_cube"), nullptr);
  for (const char* cube : {"blue_cube", "red_cube", "green_cube", "orange_cube"}) {
    const ObjectEstimate* o = est.find(cube);
    ASSERT_NE(o, nullptr) << cube;
    EXPECT_LT((o->position - v.scene.object(cube)->pose.position).norm(), 0.002) << cube;
  }
}

}  // namespace
}  // namespace narrate::perception
