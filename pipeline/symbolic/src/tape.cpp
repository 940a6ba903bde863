#include <cmath>
#include <limits>
#include <stdexcept>

#include "narrate/symbolic/tape.hpp"

namespace narrate::symbolic {

// o[i] = expr for every lane, in blocks of four lanes.
// (Results never alias operands: see the slot allocation above.)
#define NARRATE_LANES(expr) \
  _Pragma("GCC ivdep") for (std::size_t i = 0; i < lanes; ++i) o[i] = (expr)

Tape::Tape(const Graph& graph, std::span<const NodeId> outputs, std::uint32_t num_inputs)
    : num_inputs_(num_inputs) {
  const auto mark = graph.reachable(outputs);
  const std::size_t n = mark.size();
  constexpr std::uint32_t kUnassigned = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> slot(n, kUnassigned);
  std::uint32_t next = num_inputs;

  // Leaves first: inputs live in their own slots, constants get fixed slots.
  for (NodeId id = 0; id < n; ++id) {
    if (!mark[id]) continue;
    const Node& node = graph[id];
    if (node.op == Op::Input) {
      const auto index = static_cast<std::uint32_t>(node.value);
      if (index >= num_inputs)
        throw std::invalid_argument("tape: input index " + std::to_string(index) +
                                    " >= number of inputs " + std::to_string(num_inputs));
      slot[id] = index;
    } else if (node.op == Op::Const) {
      slot[id] = next++;
      constants_.emplace_back(slot[id], node.value);
    }
  }

  // Last use of every node, in instruction order; outputs stay live to the end.
  constexpr std::size_t kForever = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> last_use(n, 0);
  std::size_t position = 0;
  for (NodeId id = 0; id < n; ++id) {
    if (!mark[id] || slot[id] != kUnassigned) continue;
    const Node& node = graph[id];
    const int k = arity(node.op);
    if (k >= 1) last_use[node.a] = position;
    if (k >= 2) last_use[node.b] = position;
    if (k >= 3) last_use[node.c] = position;
    ++position;
  }
  for (NodeId out : outputs) last_use[out] = kForever;

  std::vector<std::uint32_t> free_slots;
  const std::uint32_t first_temp = next;
  position = 0;
  for (NodeId id = 0; id < n; ++id) {
    if (!mark[id] || graph[id].op == Op::Input || graph[id].op == Op::Const) continue;
    const Node& node = graph[id];
    std::uint32_t out;
    if (!free_slots.empty()) {
      out = free_slots.back();
      free_slots.pop_back();
    } else {
      out = next++;
    }
    slot[id] = out;
    const int k = arity(node.op);
    Instruction ins{node.op,
                    out,
                    k >= 1 ? slot[node.a] : 0,
                    k >= 2 ? slot[node.b] : 0,
                    k >= 3 ? slot[node.c] : 0,
                    node.value};
    code_.push_back(ins);
    // Free operands after allocating the result, so a result never aliases its operands.
    const NodeId operands[3] = {k >= 1 ? node.a : kNoNode, k >= 2 ? node.b : kNoNode,
                                k >= 3 ? node.c : kNoNode};
    for (int i = 0; i < k; ++i) {
      const NodeId o = operands[i];
      bool seen = false;
      for (int j = 0; j < i; ++j) seen = seen || operands[j] == o;
      if (!seen && last_use[o] == position && slot[o] >= first_temp) free_slots.push_back(slot[o]);
    }
    ++position;
  }
  num_slots_ = next;
  for (NodeId out : outputs) output_slots_.push_back(slot[out]);
}

// Lanes come in blocks of four (the Evaluator pads), so every loop is whole vectors with no
// remainder; the AVX2 clone is picked at load time where the CPU has it.
__attribute__((target_clones("avx2", "default"))) void Tape::run(double* ws,
                                                                 std::size_t lanes) const {
  for (const Instruction& ins : code_) {
    double* __restrict o = ws + static_cast<std::size_t>(ins.out) * lanes;
    const double* __restrict a = ws + static_cast<std::size_t>(ins.a) * lanes;
    const double* __restrict b = ws + static_cast<std::size_t>(ins.b) * lanes;
    const double* __restrict c = ws + static_cast<std::size_t>(ins.c) * lanes;
    const double v = ins.value;
    switch (ins.op) {
      case Op::Const:
      case Op::Input:
        break;
      case Op::Add:
        NARRATE_LANES(a[i] + b[i]);
        break;
      case Op::Sub:
        NARRATE_LANES(a[i] - b[i]);
        break;
      case Op::Mul:
        NARRATE_LANES(a[i] * b[i]);
        break;
      case Op::Div:
        NARRATE_LANES(a[i] / b[i]);
        break;
      case Op::DivSafe:
        NARRATE_LANES(b[i] == 0.0 ? 0.0 : a[i] / b[i]);
        break;
      case Op::Neg:
        NARRATE_LANES(-a[i]);
        break;
      case Op::PowC:
        NARRATE_LANES(std::pow(a[i], v));
        break;
      case Op::Pow:
        NARRATE_LANES(std::pow(a[i], b[i]));
        break;
      case Op::Sqrt:
        NARRATE_LANES(std::sqrt(a[i]));
        break;
      case Op::Exp:
        NARRATE_LANES(std::exp(a[i]));
        break;
      case Op::Log:
        NARRATE_LANES(std::log(a[i]));
        break;
      case Op::Sin:
        NARRATE_LANES(std::sin(a[i]));
        break;
      case Op::Cos:
        NARRATE_LANES(std::cos(a[i]));
        break;
      case Op::Tan:
        NARRATE_LANES(std::tan(a[i]));
        break;
      case Op::Atan2:
        NARRATE_LANES(std::atan2(a[i], b[i]));
        break;
      case Op::Abs:
        NARRATE_LANES(std::fabs(a[i]));
        break;
      case Op::Sign:
        NARRATE_LANES(static_cast<double>((a[i] > 0.0) - (a[i] < 0.0)));
        break;
      case Op::Max:
        NARRATE_LANES(a[i] >= b[i] ? a[i] : b[i]);
        break;
      case Op::Min:
        NARRATE_LANES(a[i] <= b[i] ? a[i] : b[i]);
        break;
      case Op::Lt:
        NARRATE_LANES(a[i] < b[i] ? 1.0 : 0.0);
        break;
      case Op::Le:
        NARRATE_LANES(a[i] <= b[i] ? 1.0 : 0.0);
        break;
      case Op::Gt:
        NARRATE_LANES(a[i] > b[i] ? 1.0 : 0.0);
        break;
      case Op::Ge:
        NARRATE_LANES(a[i] >= b[i] ? 1.0 : 0.0);
        break;
      case Op::Eq:
        NARRATE_LANES(a[i] == b[i] ? 1.0 : 0.0);
        break;
      case Op::Ne:
        NARRATE_LANES(a[i] != b[i] ? 1.0 : 0.0);
        break;
      case Op::IfElse:
        NARRATE_LANES(a[i] != 0.0 ? b[i] : c[i]);
        break;
    }
  }
}

Evaluator::Evaluator(std::shared_ptr<const Tape> tape, std::size_t lanes)
    : tape_(std::move(tape)), lanes_(lanes), stride_((lanes + 3) / 4 * 4) {
  work_.assign(static_cast<std::size_t>(tape_->num_slots()) * stride_, 0.0);
  for (const auto& [slot, value] : tape_->constants())
    for (std::size_t l = 0; l < stride_; ++l)
      work_[static_cast<std::size_t>(slot) * stride_ + l] = value;
}

}  // namespace narrate::symbolic
