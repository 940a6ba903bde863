// OD answers are found inside prose or fences, and validated strictly.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "narrate/dialect/formulation.hpp"

namespace narrate::dialect {
namespace {

using ::testing::HasSubstr;

std::string error_of(const std::string& text) {
  try {
    parse_od_answer(text);
  } catch (const DialectError& e) {
    return e.what();
  }
  return {};
}

TEST(OdAnswer, PlainObject) {
  const auto a = parse_od_answer(
      R"J({"objective": "ca.sumsqr(x)", "equality_constraints": [], "inequality_constraints": ["x[2] - 1"]})J");
  EXPECT_EQ(a.objective, "ca.sumsqr(x)");
  EXPECT_TRUE(a.equality_constraints.empty());
  EXPECT_EQ(a.inequality_constraints, std::vector<std::string>{"x[2] - 1"});
}

TEST(OdAnswer, InsideAJsonFenceWithProse) {
  const auto a = parse_od_answer(
      "Sure! Here is the formulation:\n```json\n{\"objective\": \"psi**2\",\n"
      " \"equality_constraints\": [\"x[0] - 0.5\"], \"inequality_constraints\": []}\n```\nDone.");
  EXPECT_EQ(a.objective, "psi**2");
  EXPECT_EQ(a.equality_constraints.size(), 1u);
}

TEST(OdAnswer, InsideProseWithoutFence) {
  const auto a = parse_od_answer(
      "I think {this} is what you need: {\"objective\": \"ca.norm_2(x - red_cube.position)\"} "
      "and nothing {else}.");
  EXPECT_EQ(a.objective, "ca.norm_2(x - red_cube.position)");
}

TEST(OdAnswer, BracesInsideStringsDoNotConfuseExtraction) {
  const auto a = parse_od_answer(R"J(answer: {"objective": "x[0] }{ 1"})J");
  EXPECT_EQ(a.objective, "x[0] }{ 1");
}

TEST(OdAnswer, MissingConstraintListsDefaultToEmpty) {
  const auto a = parse_od_answer(R"J({"objective": "0", "equality_constraints": null})J");
  EXPECT_TRUE(a.equality_constraints.empty());
  EXPECT_TRUE(a.inequality_constraints.empty());
}

TEST(OdAnswer, RejectsWhatIsNotAnAnswer) {
  EXPECT_THAT(error_of("no json here"), HasSubstr("no JSON object found in \"no json here\""));
  EXPECT_THAT(error_of(""), HasSubstr("answer: is empty"));
  EXPECT_THAT(error_of(std::string(500, 'a')), HasSubstr("aaa...\""));  // quoted, but not all of it
  EXPECT_THAT(error_of("{\"objective\": "), HasSubstr("no JSON object found"));
  EXPECT_THAT(error_of("```json\n{\"objective\": \"x\",}\n```"),
              HasSubstr("no valid JSON object found"));
  EXPECT_THAT(error_of(R"J({"goal": "x"})J"), HasSubstr("no \"objective\""));
  EXPECT_THAT(error_of(R"J({"objective": 3})J"),
              HasSubstr("objective: expected a string expression"));
  EXPECT_THAT(error_of(R"J({"objective": "0", "inequality_constraint": []})J"),
              HasSubstr("did you mean \"inequality_constraints\"?"));
  EXPECT_THAT(error_of(R"J({"objective": "0", "equality_constraints": "x[0]"})J"),
              HasSubstr("write [\"...\"] even for one constraint"));
  EXPECT_THAT(error_of(R"J({"objective": "0", "equality_constraints": [1]})J"),
              HasSubstr("equality_constraints[0]: expected a string expression, found number"));
}

TEST(OdAnswer, SizeLimit) {
  const std::string big = "{\"objective\": \"" + std::string(70000, '1') + "\"}";
  EXPECT_THAT(error_of(big), HasSubstr("the limit is 65536"));
}

TEST(OdAnswer, RoundTripsThroughJson) {
  OdAnswer a{"ca.sumsqr(x)", {"x[0]"}, {"x[1] - 1", "psi"}};
  const auto b = parse_od_answer(to_json(a));
  EXPECT_EQ(b.objective, a.objective);
  EXPECT_EQ(b.equality_constraints, a.equality_constraints);
  EXPECT_EQ(b.inequality_constraints, a.inequality_constraints);
}

}  // namespace
}  // namespace narrate::dialect
