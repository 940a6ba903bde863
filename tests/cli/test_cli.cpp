// The narrate binary as users and later checks call it: outputs, JSON shapes, exit codes.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli/run_cli.hpp"

#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace narrate {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

using testing::CliRun;

CliRun narrate(const std::string& args) { return testing::run_narrate(args); }

std::string fixture(const char* name) { return std::string(FIXTURES) + "/" + name; }

TEST(Cli, HelpAndUnknownCommands) {
  EXPECT_EQ(narrate("--help").code, 0);
  EXPECT_THAT(narrate("--help").out, HasSubstr("od check"));
  EXPECT_EQ(narrate("od check --help").code, 0);
  EXPECT_THAT(narrate("od check --help").out, HasSubstr("usage: narrate od check"));
  const CliRun bad = narrate("fly");
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("unknown command \"fly\""));
  EXPECT_EQ(narrate("od").code, 2);
  EXPECT_EQ(narrate("od eval --scene").code, 2);
  EXPECT_THAT(narrate("od eval --bogus 1").err, HasSubstr("unknown option --bogus"));
  EXPECT_EQ(narrate("--log-level loud version").code, 2);
  EXPECT_EQ(narrate("--log-level debug version").code, 0);
  EXPECT_EQ(narrate("version").out.rfind("narrate ", 0), 0u);
}

TEST(Cli, OdCheckAcceptsAFencedAnswer) {
  const CliRun r = narrate("od check " + fixture("od_above_blue.json"));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("ok\n", 0), 0u);
  EXPECT_THAT(r.out, HasSubstr("inequality_constraints: 4 (4 scalar, 4 collision-style"));
  const CliRun j = narrate("od check --json " + fixture("od_vector_constraint.json"));
  ASSERT_EQ(j.code, 0);
  const json out = json::parse(j.out);
  EXPECT_EQ(out["equality_scalars"], 2);
  EXPECT_EQ(out["inequality_scalars"], 1);
}

TEST(Cli, OdCheckRejectsThePaperTypo) {
  const CliRun r = narrate("od check " + fixture("od_steak_typo.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err,
              HasSubstr("objective: unexpected name `ht` after a complete expression at col 73"));
  const CliRun s =
      narrate("od check --scene " + fixture("scene_steak.json") + " " + fixture("od_steak.json"));
  EXPECT_EQ(s.code, 0) << s.err;
  EXPECT_EQ(narrate("od check /nonexistent.json").code, 2);
}

TEST(Cli, OdEvalValuesAndGradients) {
  const CliRun r = narrate("od eval --grad --scene " + fixture("scene_cubes.json") + " --od " +
                           fixture("od_above_blue.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_NEAR(out["objective"]["value"].get<double>(), 0.0587, 1e-12);
  const auto g = out["objective"]["grad"]["x"];
  EXPECT_NEAR(g[0].get<double>(), -0.34, 1e-12);
  EXPECT_NEAR(g[1].get<double>(), 0.34, 1e-12);
  EXPECT_NEAR(g[2].get<double>(), -0.06, 1e-12);
  EXPECT_EQ(out["objective"]["grad"]["psi"].get<double>(), 0.0);
  ASSERT_EQ(out["inequality_constraints"].size(), 4u);
  const double c0 = out["inequality_constraints"][0]["value"][0].get<double>();
  EXPECT_NEAR(c0, 0.04 - std::sqrt(0.17 * 0.17 * 2 + 0.01 * 0.01), 1e-12);
  EXPECT_TRUE(out["inequality_constraints"][0]["grad"].is_array());
  EXPECT_EQ(out["equality_constraints"].size(), 0u);
}

TEST(Cli, OdEvalVectorConstraintsAndTwoArms) {
  const CliRun v = narrate("od eval --grad --scene " + fixture("scene_cubes.json") + " --od " +
                           fixture("od_vector_constraint.json"));
  ASSERT_EQ(v.code, 0) << v.err;
  const json out = json::parse(v.out);
  ASSERT_EQ(out["equality_constraints"][0]["value"].size(), 2u);
  EXPECT_NEAR(out["equality_constraints"][0]["value"][0].get<double>(), 0.33 - 0.4, 1e-12);
  EXPECT_EQ(out["equality_constraints"][0]["grad"][1]["x"][1].get<double>(), 1.0);
  const CliRun d = narrate("od eval --grad --scene " + fixture("scene_steak.json") + " --od " +
                           fixture("od_steak.json"));
  ASSERT_EQ(d.code, 0) << d.err;
  const json two = json::parse(d.out);
  EXPECT_TRUE(two["objective"]["grad"].contains("x_left"));
  EXPECT_TRUE(two["objective"]["grad"].contains("psi_right"));
  EXPECT_NEAR(two["equality_constraints"][0]["value"][0].get<double>(), 0.0, 1e-15);
}

TEST(Cli, OdEvalBadInput) {
  const CliRun r = narrate("od eval --scene " + fixture("scene_cubes.json") + " --od " +
                           fixture("od_steak.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("unknown name `x_left`"));
  const CliRun s =
      narrate("od eval --scene " + fixture("od_steak.json") + " --od " + fixture("od_steak.json"));
  EXPECT_EQ(s.code, 2);
  EXPECT_THAT(s.err, HasSubstr("unknown key"));
}

TEST(Cli, MpcSolveRunsRecedingHorizonSteps) {
  const CliRun r = narrate("mpc solve --steps 40 --scene " + fixture("scene_cubes.json") +
                           " --od " + fixture("od_above_blue.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = json::parse(r.out);
  ASSERT_EQ(out["steps"].size(), 40u);
  EXPECT_EQ(out["stats"]["holds"], 0);
  EXPECT_EQ(out["stats"]["kkt_fallbacks"], 0);  // counted, and none without a failure
  EXPECT_EQ(out["stats"]["stage_inequalities"], 12);
  const auto x = out["final"]["robots"][0]["x"];
  EXPECT_NEAR(x[0].get<double>(), 0.5, 0.005);
  EXPECT_NEAR(x[1].get<double>(), 0.0, 0.005);
  EXPECT_NEAR(x[2].get<double>(), 0.06, 0.005);
  EXPECT_TRUE(out["steps"][0]["dJ"].is_null());
  EXPECT_TRUE(out["steps"][1]["dJ"].is_number());
  EXPECT_EQ(narrate("mpc solve --steps 0 --scene " + fixture("scene_cubes.json") + " --od " +
                    fixture("od_above_blue.json"))
                .code,
            2);
}

}  // namespace
}  // namespace narrate
