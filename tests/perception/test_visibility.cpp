// What a depth image says about a point: in plain view, hidden behind something nearer, out of
// view, or unknown (no returns).

#include <gtest/gtest.h>

#include "narrate/core/error.hpp"
#include "narrate/perception/scene_tracker.hpp"
#include "narrate/perception/visibility.hpp"

namespace narrate::perception {
namespace {

// A 640x480 camera at the world origin looking along +z, every pixel at `mm`.
struct Flat {
  CameraCalibration calibration;
  CameraFrame frame;
  explicit Flat(std::uint16_t mm) {
    PinholeIntrinsics k;
    calibration.camera = "front";
    calibration.info = CameraInfo::from(k);
    frame.camera = "front";
    frame.info = calibration.info;
    frame.depth.width = k.width;
    frame.depth.height = k.height;
    frame.depth.data.assign(static_cast<std::size_t>(k.width) * k.height, mm);
  }
  // Every pixel within `r` px of the image centre at `mm`.
  void patch(int r, std::uint16_t mm) {
    for (int y = 240 - r; y <= 240 + r; ++y)
      for (int x = 320 - r; x <= 320 + r; ++x)
        frame.depth.data[static_cast<std::size_t>(y) * frame.depth.width + x] = mm;
  }
};

TEST(Visibility, TheDepthAroundAPointTellsPlainViewFromHidden) {
  const Eigen::Vector3d cube(0.0, 0.0, 1.0);  // a 4 cm cube 1 m ahead
  Flat table(1020);                           // the table behind it
  EXPECT_EQ(visibility(table.frame, table.calibration, cube, 0.02), Visibility::Visible);
  table.patch(20, 990);  // the cube's own front face: not an occluder
  EXPECT_EQ(visibility(table.frame, table.calibration, cube, 0.02), Visibility::Visible);
  table.patch(20, 850);  // an arm 15 cm in front
  EXPECT_EQ(visibility(table.frame, table.calibration, cube, 0.02), Visibility::Hidden);
  Flat none(0);  // no returns
  EXPECT_EQ(visibility(none.frame, none.calibration, cube, 0.02), Visibility::Unknown);
  EXPECT_EQ(visibility(table.frame, table.calibration, Eigen::Vector3d(0, 0, -1), 0.02),
            Visibility::OutOfView);
  EXPECT_EQ(visibility(table.frame, table.calibration, Eigen::Vector3d(5, 0, 1), 0.02),
            Visibility::OutOfView);
  CameraFrame colour_only = table.frame;
  colour_only.depth = {};
  EXPECT_EQ(visibility(colour_only, table.calibration, cube, 0.02), Visibility::Unknown);
}

TEST(SceneTracker, AnObjectKnownToBeHiddenKeepsItsEstimateFresh) {
  DescribedObject cube;
  cube.state.name = "red_cube";
  cube.state.size = 0.04;
  SceneTracker tracker({cube});
  SceneEstimate first;
  first.stamp = 0.0;
  ObjectEstimate e;
  e.name = "red_cube";
  e.position = Eigen::Vector3d(0.5, 0.1, 0.02);
  e.confidence = 0.9;
  first.objects = {e};
  tracker.update(first, {});
  const double limit = tracker.options().stale_after_s;
  tracker.hidden("red_cube", 2 * limit);  // an arm stood in front of it until then
  const auto objects = tracker.objects(2.5 * limit, {});
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_FALSE(objects[0].stale);
  EXPECT_DOUBLE_EQ(objects[0].stamp, 0.0);  // still its last observation
  EXPECT_TRUE(tracker.objects(3.5 * limit, {})[0].stale);
  tracker.hidden("no_such_object", 1.0);  // ignored
}

TEST(Visibility, TheSelfFilterRemovesTheRobotsDepthButNotWhatItHoldsInFront) {
  Flat view(1000);
  std::vector<float> robot(view.frame.depth.data.size(), 0.0f);
  const auto at = [&](int x, int y) { return static_cast<std::size_t>(y) * 640 + x; };
  for (int y = 200; y < 280; ++y)
    for (int x = 300; x < 340; ++x) robot[at(x, y)] = 0.6f;  // the hand, 0.6 m away
  view.patch(40, 600);                                       // the sensor sees it (noise aside)...
  for (int y = 235; y < 245; ++y)
    for (int x = 315; x < 325; ++x)
      view.frame.depth.data[at(x, y)] = 550;  // ...and a cube it holds 5 cm in front
  const long removed = remove_known_surface(view.frame, robot, 0.015, 2);
  EXPECT_GT(removed, 40 * 80 - 100);
  EXPECT_EQ(view.frame.depth.data[at(320, 210)], 0);     // the hand
  EXPECT_EQ(view.frame.depth.data[at(320, 240)], 550);   // the cube in front of it
  EXPECT_EQ(view.frame.depth.data[at(299, 240)], 0);     // within 2 px of its silhouette
  EXPECT_EQ(view.frame.depth.data[at(200, 240)], 1000);  // the table away from it
  EXPECT_THROW(remove_known_surface(view.frame, std::vector<float>(10, 0.0f), 0.015, 2),
               InputError);
}

}  // namespace
}  // namespace narrate::perception
