// `narrate sim ...` as users call it: JSON verdicts, pictures, and exit codes (0 whatever the
// verdict, 2 for bad input).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli/run_cli.hpp"

#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace narrate {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

using testing::CliRun;

CliRun narrate(const std::string& args) { return testing::run_narrate(args); }

std::string fixture(const std::string& name) { return std::string(SIM_FIXTURES) + "/" + name; }

json check(const std::string& args, int expected_code = 0) {
  const CliRun r = narrate("sim check " + args);
  EXPECT_EQ(r.code, expected_code) << r.err;
  if (r.code != 0) return json();
  return json::parse(r.out);
}

TEST(SimCheck, ACorrectStackSucceedsWithItsMeasures) {
  const json j = check("--task stack --state " + fixture("stack_ok.json"));
  EXPECT_EQ(j["success"], true);
  EXPECT_EQ(j["task"], "stack");
  EXPECT_EQ(j["base"], "blue_cube");
  EXPECT_EQ(j["query"], "stack all cubes on top of the blue one");
  ASSERT_TRUE(j["measures"].is_array());
  EXPECT_GE(j["measures"].size(), 7u);
  bool found = false;
  for (const auto& m : j["measures"])
    if (m["name"] == "red_cube over blue_cube: height step") {
      found = true;
      EXPECT_NEAR(m["value"].get<double>(), 0.04, 1e-9);
      EXPECT_NEAR(m["min"].get<double>(), 0.032, 1e-9);
      EXPECT_NEAR(m["max"].get<double>(), 0.048, 1e-9);
    }
  EXPECT_TRUE(found);
  EXPECT_NEAR(j["thresholds"]["column_xy"].get<double>(), 0.5, 1e-12);
}

TEST(SimCheck, AnOffsetCubeOrAnotherBaseFailsWithExitZero) {
  const json off = check("--task stack --state " + fixture("stack_offset.json"));
  EXPECT_EQ(off["success"], false);
  EXPECT_FALSE(off["reasons"].empty());
  const json red = check("--task stack --query \"stack all cubes on top of the red one\" --state " +
                         fixture("stack_ok.json"));
  EXPECT_EQ(red["base"], "red_cube");
  EXPECT_EQ(red["success"], false);
}

TEST(SimCheck, PyramidKeepsAndLs) {
  const std::string keep_blue =
      "\"build a pyramid with red and blue cube at the base and keep the blue cube at its original "
      "position\"";
  const json ok =
      check("--task pyramid --query " + keep_blue + " --state " + fixture("pyramid_keep.json"));
  EXPECT_EQ(ok["success"], true) << ok.dump();
  EXPECT_EQ(ok["keep"], json::array({"blue_cube"}));
  // Keeping red fails: it came from 10 cm away.
  const std::string keep_red =
      "\"build a pyramid with red and blue cube at the base, keep the red cube at its original "
      "position\"";
  EXPECT_EQ(check("--task pyramid --query " + keep_red + " --state " +
                  fixture("pyramid_keep.json"))["success"],
            false);
  EXPECT_EQ(check("--task l --state " + fixture("l_ok.json"))["success"], true);
  EXPECT_EQ(check("--task L --state " + fixture("stack_ok.json"))["success"], false);
}

TEST(SimCheck, BadInputExitsTwoWithAMessage) {
  CliRun r = narrate("sim check --task stak --state " + fixture("stack_ok.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("valid tasks: stack, pyramid, l, clean, wet, steak"));
  r = narrate("sim check --task clean --state " + fixture("stack_ok.json"));
  EXPECT_EQ(r.code, 2);
  r = narrate("sim check --task l --state " + fixture("missing_cube.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("orange_cube"));
  r = narrate("sim check --task l --state " + fixture("bad_position.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("objects[0].position: expected 3 numbers"));
  r = narrate("sim check --task l --state " + fixture("unknown_object.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("purple_cube"));
  r = narrate("sim check --task l --state " + fixture("truncated.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("not valid JSON"));
  r = narrate("sim check --task stack --query \"stack them all\" --state " +
              fixture("stack_ok.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("base"));
  r = narrate("sim check --task stack --state /nonexistent.json");
  EXPECT_EQ(r.code, 2);
  r = narrate("sim check --task stack");
  EXPECT_EQ(r.code, 2);
}

TEST(SimSnapshot, WritesAPictureAndRefusesBadArguments) {
  const std::string out =
      ::testing::TempDir() + "narrate_snapshot_" + std::to_string(getpid()) + ".png";
  CliRun r =
      narrate("sim snapshot --task stack --seed 3 --out " + out + " --width 160 --height 120");
  EXPECT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(std::filesystem::exists(out));
  EXPECT_GT(std::filesystem::file_size(out), 2000u);
  std::ifstream png(out, std::ios::binary);
  char magic[4] = {};
  png.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  std::filesystem::remove(out);
  // Without --seed the scene is seed 1's, as for every other command.
  r = narrate("sim snapshot --task steak --camera top --out " + out + " --width 64 --height 48");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out + r.err, HasSubstr("seed 1,"));
  std::filesystem::remove(out);
  r = narrate("sim snapshot --task stack --camera ceiling --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("viewer"));
  r = narrate("sim snapshot --task dance --out " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("steak"));
  r = narrate("sim snapshot --task stack --out /nonexistent/dir/x.png --width 64 --height 48");
  EXPECT_EQ(r.code, 2);
  r = narrate("sim snapshot --task stack --seed -1 --out " + out);
  EXPECT_EQ(r.code, 2);
}

TEST(SimThresholds, PrintsJson) {
  const CliRun r = narrate("sim thresholds --json");
  ASSERT_EQ(r.code, 0);
  const json j = json::parse(r.out);
  EXPECT_NEAR(j["drip_time"].get<double>(), 0.25, 1e-12);
  EXPECT_NEAR(j["pan_tilt_deg"].get<double>(), 20.0, 1e-12);
  EXPECT_NEAR(j["burner_tilt_deg"].get<double>(), 10.0, 1e-12);
  EXPECT_NEAR(j["clean_reversal_turn_deg"].get<double>(), 120.0, 1e-12);
  EXPECT_THAT(narrate("sim thresholds").out, HasSubstr("adjacent = 1.6"));
  EXPECT_THAT(narrate("sim --help").out, HasSubstr("sim snapshot"));
}

TEST(SimRobots, ListsEveryShippedModelWithItsJointsGripperAndTool) {
  const CliRun r = narrate("sim robots --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json robots = json::parse(r.out)["robots"];
  ASSERT_EQ(robots.size(), 2u) << r.out;  // sim/robots holds panda.urdf and ur5e.urdf
  const json& panda = robots[0];
  EXPECT_EQ(panda["name"], "panda");
  ASSERT_EQ(panda["arm_joints"].size(), 7u);
  EXPECT_EQ(panda["arm_joints"][0]["name"], "panda_joint1");
  EXPECT_EQ(panda["arm_joints"][3]["upper"], -0.0698);  // the URDF's limits, not defaults
  EXPECT_EQ(panda["arm_joints"][4]["effort"], 12.0);
  EXPECT_EQ(panda["finger_joints"].size(), 2u);
  EXPECT_EQ(panda["tool_link"], "panda_hand_tcp");
  EXPECT_EQ(panda["home"].size(), 7u);
  EXPECT_NEAR(panda["mass_kg"].get<double>(), 17.45, 0.01);
  const json& ur5e = robots[1];
  EXPECT_EQ(ur5e["name"], "ur5e");
  EXPECT_EQ(ur5e["arm_joints"].size(), 6u);
  EXPECT_EQ(ur5e["finger_joints"].size(), 2u) << "the parallel gripper at its flange";
  EXPECT_EQ(ur5e["tool_link"], "gripper_tcp");
  EXPECT_FALSE(ur5e["arm_joints"][5].contains("lower")) << "a continuous joint has no bounds";
  // The same for people, one line per model and one per joint.
  const CliRun text = narrate("sim robots");
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("panda ("));
  EXPECT_THAT(text.out, HasSubstr("7 arm joints, a gripper of 2 fingers (70 N each)"));
  EXPECT_THAT(text.out, HasSubstr("ur5e ("));
  EXPECT_THAT(text.out, HasSubstr("6 arm joints, a gripper of 2 fingers (117 N each)"));
  EXPECT_EQ(narrate("sim robots --jsn").code, 2);
}

}  // namespace
}  // namespace narrate
