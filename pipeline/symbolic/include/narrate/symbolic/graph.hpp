#pragma once
// A scalar expression DAG with hash-consing (common subexpressions are shared), constant folding
// and algebraic simplification on construction, and exact symbolic derivatives.

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace narrate::symbolic {

using NodeId = std::uint32_t;
inline constexpr NodeId kNoNode = 0xFFFFFFFFu;

/// Scalar operations. Comparisons yield 1.0 / 0.0. DivSafe(a, b) is a / b, or 0 where b == 0: it is
/// what derivative expressions use so that they stay finite at non-smooth points (a norm at zero).
enum class Op : std::uint8_t {
  Const,
  Input,
  Add,
  Sub,
  Mul,
  Div,
  DivSafe,
  Neg,
  PowC,  ///< a ** value, constant exponent
  Pow,   ///< a ** b
  Sqrt,
  Exp,
  Log,
  Sin,
  Cos,
  Tan,
  Atan2,  ///< atan2(a = y, b = x)
  Abs,
  Sign,
  Max,
  Min,
  Lt,
  Le,
  Gt,
  Ge,
  Eq,
  Ne,
  IfElse,  ///< a != 0 ? b : c
};

/// Number of operands of an operation.
int arity(Op op);
/// Lower-case name of an operation, for printing.
const char* op_name(Op op);
/// The numeric semantics of every operation; constant folding and the tape both follow it.
double apply(Op op, double a, double b, double c, double value);

/// One node of the graph. Children always have smaller ids than their parent (topological order).
struct Node {
  Op op = Op::Const;
  NodeId a = kNoNode, b = kNoNode, c = kNoNode;
  double value = 0.0;   ///< Const: the value; PowC: the exponent; Input: the input index
  bool nonneg = false;  ///< provably >= 0 (used to simplify sqrt(s)**2 -> s)
};

/// Thrown when a graph would exceed its node limit (hostile or runaway input).
class GraphLimitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A lower-triangular Hessian entry d2f / dx_row dx_col (row >= col) as a node.
struct HessianEntry {
  std::uint32_t row, col;
  NodeId node;
};

/// The expression DAG; builders simplify and share nodes, so equal expressions get equal ids.
class Graph {
 public:
  explicit Graph(std::size_t max_nodes = 500000);

  NodeId constant(double v);
  NodeId input(std::uint32_t index);

  NodeId add(NodeId a, NodeId b) { return make(Op::Add, a, b); }
  NodeId sub(NodeId a, NodeId b) { return make(Op::Sub, a, b); }
  NodeId mul(NodeId a, NodeId b) { return make(Op::Mul, a, b); }
  NodeId div(NodeId a, NodeId b) { return make(Op::Div, a, b); }
  NodeId div_safe(NodeId a, NodeId b) { return make(Op::DivSafe, a, b); }
  NodeId neg(NodeId a) { return make(Op::Neg, a); }
  NodeId powc(NodeId a, double exponent);
  NodeId pow(NodeId a, NodeId b);
  NodeId unary(Op op, NodeId a) { return make(op, a); }
  NodeId binary(Op op, NodeId a, NodeId b) { return make(op, a, b); }
  NodeId if_else(NodeId cond, NodeId then_value, NodeId else_value) {
    return make(Op::IfElse, cond, then_value, else_value);
  }
  /// Generic builder: simplifies, folds constants and shares equal nodes.
  NodeId make(Op op, NodeId a, NodeId b = kNoNode, NodeId c = kNoNode, double value = 0.0);

  const Node& operator[](NodeId id) const { return nodes_[id]; }
  std::size_t size() const { return nodes_.size(); }
  std::size_t max_nodes() const { return max_nodes_; }
  bool is_constant(NodeId id) const { return nodes_[id].op == Op::Const; }
  bool is_constant(NodeId id, double v) const {
    return nodes_[id].op == Op::Const && nodes_[id].value == v;
  }

  /// Exact gradient of f with respect to the given Input nodes (reverse mode, symbolic).
  std::vector<NodeId> gradient(NodeId f, std::span<const NodeId> wrt);
  /// Structurally non-zero lower-triangular entries of the Hessian of f w.r.t. `wrt`.
  std::vector<HessianEntry> hessian_lower(NodeId f, std::span<const NodeId> wrt);
  /// Rebuilds `roots` with Input nodes replaced (input index -> expression).
  std::vector<NodeId> substitute(std::span<const NodeId> roots,
                                 const std::unordered_map<std::uint32_t, NodeId>& replacement);
  /// Input indices a node depends on, sorted.
  std::vector<std::uint32_t> inputs_of(NodeId id) const;
  /// Evaluates a node at the given input values (reference path for tests and one-off checks).
  double evaluate(NodeId id, std::span<const double> inputs) const;
  /// Renders a node as text (for diagnostics and tests).
  std::string to_string(NodeId id) const;
  /// Marks (by id) every node the roots depend on, roots included.
  std::vector<char> reachable(std::span<const NodeId> roots) const;

 private:
  struct Key {
    Op op;
    NodeId a, b, c;
    std::uint64_t bits;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const noexcept;
  };

  NodeId simplify(Op op, NodeId a, NodeId b, NodeId c, double value, bool& done);
  NodeId intern(Op op, NodeId a, NodeId b, NodeId c, double value);

  std::vector<Node> nodes_;
  std::unordered_map<Key, NodeId, KeyHash> memo_;
  std::size_t max_nodes_;
};

}  // namespace narrate::symbolic
