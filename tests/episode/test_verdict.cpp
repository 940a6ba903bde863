// The verdict's "perception" object: what the perception participant reports travels as it,
// and comes back as the same figures; a report with a field of the wrong type names the field.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "narrate/core/error.hpp"
#include "narrate/runner/verdict.hpp"

namespace narrate::runner {
namespace {

TEST(Verdict, ThePerceptionFiguresComeBackAsTheyWent) {
  PerceptionFigures f;
  f.frames = 272;
  f.rejected_frames = 3;
  f.latency_ms_median = 7.5;
  f.latency_ms_p99 = 11.25;
  f.error_mm_median = 0.49;
  f.error_mm_max = 3.7;
  f.error_samples = 470;
  f.worst_object = "blue_cube";
  f.yaw_error_deg_median = 0.25;
  f.yaw_error_deg_max = 1.5;
  f.worst_yaw_object = "red_cube";
  f.stale_waits = 2;
  f.planned_on_estimate = false;
  f.calibration = {"front: 1.72 mm, 0.119 deg off the true pose"};
  const nlohmann::json j = perception_json(f);
  EXPECT_EQ(j["planned_on"], "ground_truth");
  const PerceptionFigures back = perception_from_json(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(back.frames, 272);
  EXPECT_EQ(back.rejected_frames, 3);
  EXPECT_DOUBLE_EQ(back.latency_ms_median, 7.5);
  EXPECT_DOUBLE_EQ(back.latency_ms_p99, 11.25);
  EXPECT_DOUBLE_EQ(back.error_mm_median, 0.49);
  EXPECT_DOUBLE_EQ(back.error_mm_max, 3.7);
  EXPECT_EQ(back.error_samples, 470);
  EXPECT_EQ(back.worst_object, "blue_cube");
  EXPECT_DOUBLE_EQ(back.yaw_error_deg_median, 0.25);
  EXPECT_DOUBLE_EQ(back.yaw_error_deg_max, 1.5);
  EXPECT_EQ(back.worst_yaw_object, "red_cube");
  EXPECT_EQ(back.stale_waits, 2);
  EXPECT_FALSE(back.planned_on_estimate);
  EXPECT_EQ(back.calibration, f.calibration);
  // A field left out keeps its default.
  EXPECT_EQ(perception_from_json(nlohmann::json{{"frames", 5}}).error_samples, 0);
}

TEST(Verdict, APerceptionReportWithAFieldOfTheWrongTypeNamesIt) {
  EXPECT_THAT(
      [] {
        perception_from_json(nlohmann::json{{"frames", "many"}});
      },
      ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("\"frames\" is string")));
  EXPECT_THAT([] { perception_from_json(nlohmann::json::array()); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("not a JSON object")));
}

}  // namespace
}  // namespace narrate::runner
