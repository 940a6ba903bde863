#include <gtest/gtest.h>

#include <random>

#include "narrate/symbolic/tape.hpp"

namespace narrate::symbolic {
namespace {

// Every op, evaluated by the tape in several lanes, matches the reference evaluator.
TEST(Tape, MatchesReferenceEvaluationInEveryLane) {
  Graph g;
  const NodeId a = g.input(0), b = g.input(1), c = g.input(2);
  std::vector<NodeId> outs;
  for (Op op : {Op::Add, Op::Sub, Op::Mul, Op::Div, Op::DivSafe, Op::Pow, Op::Atan2, Op::Max,
                Op::Min, Op::Lt, Op::Le, Op::Gt, Op::Ge, Op::Eq, Op::Ne})
    outs.push_back(g.binary(op, a, b));
  for (Op op : {Op::Neg, Op::Sqrt, Op::Exp, Op::Log, Op::Sin, Op::Cos, Op::Tan, Op::Abs, Op::Sign})
    outs.push_back(g.unary(op, a));
  outs.push_back(g.powc(a, 2.5));
  outs.push_back(g.if_else(c, a, b));
  outs.push_back(g.add(g.mul(a, b), g.constant(7.0)));
  auto tape = std::make_shared<Tape>(g, outs, 3);
  const std::size_t lanes = 5;
  Evaluator ev(tape, lanes);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.1, 2.0);
  std::vector<std::array<double, 3>> in(lanes);
  for (std::size_t l = 0; l < lanes; ++l) {
    in[l] = {u(rng), u(rng), l % 2 ? 1.0 : 0.0};
    for (int i = 0; i < 3; ++i) ev.input(i)[l] = in[l][i];
  }
  ev.run();
  for (std::size_t k = 0; k < outs.size(); ++k)
    for (std::size_t l = 0; l < lanes; ++l)
      EXPECT_DOUBLE_EQ(ev.output(static_cast<std::uint32_t>(k))[l], g.evaluate(outs[k], in[l]))
          << "output " << k << " lane " << l;
}

TEST(Tape, ReusesSlotsOfDeadTemporaries) {
  Graph g;
  NodeId acc = g.input(0);
  for (int i = 0; i < 200; ++i) acc = g.unary(Op::Sin, g.add(acc, g.constant(1.0)));
  const NodeId outs[] = {acc};
  Tape tape(g, outs, 1);
  EXPECT_EQ(tape.num_instructions(), 400u);
  EXPECT_LT(tape.num_slots(), 1u + 1u + 4u);  // input + constant + a couple of temporaries
}

TEST(Tape, RejectsInputsBeyondItsLayout) {
  Graph g;
  const NodeId outs[] = {g.input(3)};
  EXPECT_THROW(Tape(g, outs, 2), std::invalid_argument);
}

}  // namespace
}  // namespace narrate::symbolic
