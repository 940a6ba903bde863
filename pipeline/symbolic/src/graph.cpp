#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>

#include "narrate/symbolic/graph.hpp"

namespace narrate::symbolic {

int arity(Op op) {
  switch (op) {
    case Op::Const:
    case Op::Input:
      return 0;
    case Op::Neg:
    case Op::PowC:
    case Op::Sqrt:
    case Op::Exp:
    case Op::Log:
    case Op::Sin:
    case Op::Cos:
    case Op::Tan:
    case Op::Abs:
    case Op::Sign:
      return 1;
    case Op::IfElse:
      return 3;
    default:
      return 2;
  }
}

const char* op_name(Op op) {
  switch (op) {
    case Op::Const:
      return "const";
    case Op::Input:
      return "input";
    case Op::Add:
      return "add";
    case Op::Sub:
      return "sub";
    case Op::Mul:
      return "mul";
    case Op::Div:
      return "div";
    case Op::DivSafe:
      return "div_safe";
    case Op::Neg:
      return "neg";
    case Op::PowC:
      return "powc";
    case Op::Pow:
      return "pow";
    case Op::Sqrt:
      return "sqrt";
    case Op::Exp:
      return "exp";
    case Op::Log:
      return "log";
    case Op::Sin:
      return "sin";
    case Op::Cos:
      return "cos";
    case Op::Tan:
      return "tan";
    case Op::Atan2:
      return "atan2";
    case Op::Abs:
      return "abs";
    case Op::Sign:
      return "sign";
    case Op::Max:
      return "max";
    case Op::Min:
      return "min";
    case Op::Lt:
      return "lt";
    case Op::Le:
      return "le";
    case Op::Gt:
      return "gt";
    case Op::Ge:
      return "ge";
    case Op::Eq:
      return "eq";
    case Op::Ne:
      return "ne";
    case Op::IfElse:
      return "if_else";
  }
  return "?";
}

double apply(Op op, double a, double b, double c, double value) {
  switch (op) {
    case Op::Const:
      return value;
    case Op::Input:
      return std::numeric_limits<double>::quiet_NaN();
    case Op::Add:
      return a + b;
    case Op::Sub:
      return a - b;
    case Op::Mul:
      return a * b;
    case Op::Div:
      return a / b;
    case Op::DivSafe:
      return b == 0.0 ? 0.0 : a / b;
    case Op::Neg:
      return -a;
    case Op::PowC:
      return std::pow(a, value);
    case Op::Pow:
      return std::pow(a, b);
    case Op::Sqrt:
      return std::sqrt(a);
    case Op::Exp:
      return std::exp(a);
    case Op::Log:
      return std::log(a);
    case Op::Sin:
      return std::sin(a);
    case Op::Cos:
      return std::cos(a);
    case Op::Tan:
      return std::tan(a);
    case Op::Atan2:
      return std::atan2(a, b);
    case Op::Abs:
      return std::fabs(a);
    case Op::Sign:
      return static_cast<double>((a > 0.0) - (a < 0.0));
    case Op::Max:
      return a >= b ? a : b;
    case Op::Min:
      return a <= b ? a : b;
    case Op::Lt:
      return a < b ? 1.0 : 0.0;
    case Op::Le:
      return a <= b ? 1.0 : 0.0;
    case Op::Gt:
      return a > b ? 1.0 : 0.0;
    case Op::Ge:
      return a >= b ? 1.0 : 0.0;
    case Op::Eq:
      return a == b ? 1.0 : 0.0;
    case Op::Ne:
      return a != b ? 1.0 : 0.0;
    case Op::IfElse:
      return a != 0.0 ? b : c;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::size_t Graph::KeyHash::operator()(const Key& k) const noexcept {
  std::uint64_t h = static_cast<std::uint64_t>(k.op) * 0x9E3779B97F4A7C15ull;
  auto mix = [&h](std::uint64_t v) { h ^= v + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2); };
  mix(k.a);
  mix(k.b);
  mix(k.c);
  mix(k.bits);
  return static_cast<std::size_t>(h);
}

Graph::Graph(std::size_t max_nodes) : max_nodes_(max_nodes) { nodes_.reserve(256); }

NodeId Graph::constant(double v) {
  if (v == 0.0) v = 0.0;  // one zero: -0.0 and 0.0 share a node
  if (std::isnan(v)) v = std::numeric_limits<double>::quiet_NaN();
  return intern(Op::Const, kNoNode, kNoNode, kNoNode, v);
}

NodeId Graph::input(std::uint32_t index) {
  return intern(Op::Input, kNoNode, kNoNode, kNoNode, static_cast<double>(index));
}

NodeId Graph::powc(NodeId a, double e) {
  if (is_constant(a)) return constant(std::pow(nodes_[a].value, e));
  if (e == 0.0) return constant(1.0);
  if (e == 1.0) return a;
  if (e == 2.0) return mul(a, a);
  if (e == 3.0) return mul(mul(a, a), a);
  if (e == 4.0) {
    const NodeId s = mul(a, a);
    return mul(s, s);
  }
  if (e == 0.5) return unary(Op::Sqrt, a);
  if (e == -1.0) return div(constant(1.0), a);
  return intern(Op::PowC, a, kNoNode, kNoNode, e);
}

NodeId Graph::pow(NodeId a, NodeId b) {
  if (is_constant(b)) return powc(a, nodes_[b].value);
  return intern(Op::Pow, a, b, kNoNode, 0.0);
}

NodeId Graph::make(Op op, NodeId a, NodeId b, NodeId c, double value) {
  if (op == Op::Const) return constant(value);
  if (op == Op::Input) return input(static_cast<std::uint32_t>(value));
  if (op == Op::PowC) return powc(a, value);
  if (op == Op::Pow) return pow(a, b);
  const int n = arity(op);
  const bool all_const = is_constant(a) && (n < 2 || is_constant(b)) && (n < 3 || is_constant(c));
  if (all_const) {
    return constant(apply(op, nodes_[a].value, n >= 2 ? nodes_[b].value : 0.0,
                          n >= 3 ? nodes_[c].value : 0.0, value));
  }
  bool done = false;
  const NodeId simplified = simplify(op, a, b, c, value, done);
  if (done) return simplified;
  return intern(op, a, b, c, value);
}

NodeId Graph::simplify(Op op, NodeId a, NodeId b, NodeId c, double value, bool& done) {
  (void)value;
  done = true;
  auto is = [this](NodeId id, double v) { return is_constant(id, v); };
  auto opof = [this](NodeId id) { return nodes_[id].op; };
  switch (op) {
    case Op::Add: {
      if (is(a, 0.0)) return b;
      if (is(b, 0.0)) return a;
      if (opof(b) == Op::Neg) return sub(a, nodes_[b].a);
      if (opof(a) == Op::Neg) return sub(b, nodes_[a].a);
      if (a == b) return mul(constant(2.0), a);
      // c1 * t + c2 * t -> (c1 + c2) * t (also with c = 1 on either side).
      auto split = [&](NodeId id, double& coeff) {
        if (opof(id) == Op::Mul && is_constant(nodes_[id].a)) {
          coeff = nodes_[nodes_[id].a].value;
          return nodes_[id].b;
        }
        coeff = 1.0;
        return id;
      };
      double ca = 1.0, cb = 1.0;
      const NodeId ta = split(a, ca), tb = split(b, cb);
      if (ta == tb && !is_constant(ta)) return mul(constant(ca + cb), ta);
      if (a > b) return add(b, a);
      break;
    }
    case Op::Sub:
      if (is(b, 0.0)) return a;
      if (is(a, 0.0)) return neg(b);
      if (a == b) return constant(0.0);
      if (opof(b) == Op::Neg) return add(a, nodes_[b].a);
      break;
    case Op::Mul: {
      if (is(a, 0.0) || is(b, 0.0)) return constant(0.0);
      if (is(a, 1.0)) return b;
      if (is(b, 1.0)) return a;
      if (is_constant(b) && !is_constant(a)) return mul(b, a);
      if (is(a, -1.0)) return neg(b);
      if (a == b && opof(a) == Op::Sqrt && nodes_[nodes_[a].a].nonneg) return nodes_[a].a;
      const bool nested =
          opof(a) == Op::Mul || opof(b) == Op::Mul || opof(a) == Op::Neg || opof(b) == Op::Neg;
      if (nested) {
        // Canonical product: constant coefficient times a left-deep chain of the other factors
        // sorted by id, latest first. Equal products then share one node, and the factors
        // common to many derivative terms (1/norm, multipliers) form shared prefixes.
        double coeff = 1.0;
        std::vector<NodeId> factors;
        bool flat = true;
        std::vector<NodeId> stack = {a, b};
        while (!stack.empty() && flat) {
          const NodeId f = stack.back();
          stack.pop_back();
          const Node& nf = nodes_[f];
          if (nf.op == Op::Const)
            coeff *= nf.value;
          else if (nf.op == Op::Neg) {
            coeff = -coeff;
            stack.push_back(nf.a);
          } else if (nf.op == Op::Mul) {
            stack.push_back(nf.a);
            stack.push_back(nf.b);
          } else
            factors.push_back(f);
          flat = factors.size() + stack.size() <= 16;
        }
        if (flat) {
          if (coeff == 0.0 || factors.empty()) return constant(coeff);
          std::sort(factors.begin(), factors.end(), std::greater<>());
          // sqrt(s) * sqrt(s) -> s for s >= 0, wherever the pair sits in the product.
          for (bool changed = true; changed;) {
            changed = false;
            for (std::size_t i = 0; i + 1 < factors.size(); ++i)
              if (factors[i] == factors[i + 1] && opof(factors[i]) == Op::Sqrt &&
                  nodes_[nodes_[factors[i]].a].nonneg) {
                const NodeId inner = nodes_[factors[i]].a;
                factors.erase(factors.begin() + static_cast<long>(i),
                              factors.begin() + static_cast<long>(i) + 2);
                if (opof(inner) == Op::Mul) {
                  factors.push_back(inner);  // keep it as one factor; fine for canonical form
                } else if (opof(inner) == Op::Const) {
                  coeff *= nodes_[inner].value;
                } else {
                  factors.push_back(inner);
                }
                std::sort(factors.begin(), factors.end(), std::greater<>());
                changed = true;
                break;
              }
          }
          if (factors.empty()) return constant(coeff);
          NodeId chain = factors[0];
          for (std::size_t i = 1; i < factors.size(); ++i)
            chain = intern(Op::Mul, std::min(chain, factors[i]), std::max(chain, factors[i]),
                           kNoNode, 0.0);
          if (coeff == 1.0) return chain;
          if (coeff == -1.0) return intern(Op::Neg, chain, kNoNode, kNoNode, 0.0);
          return intern(Op::Mul, constant(coeff), chain, kNoNode, 0.0);
        }
      }
      if (!is_constant(a) && a > b) return mul(b, a);
      break;
    }
    case Op::Div:
      if (is(a, 0.0)) return constant(0.0);
      if (is(b, 1.0)) return a;
      if (is_constant(b) && nodes_[b].value != 0.0) return mul(constant(1.0 / nodes_[b].value), a);
      break;
    case Op::DivSafe:
      if (is(a, 0.0) || is(b, 0.0)) return constant(0.0);
      if (is_constant(b)) return mul(constant(1.0 / nodes_[b].value), a);
      // One reciprocal per denominator, shared by every numerator (derivatives of a norm
      // divide many terms by the same norm).
      if (!is(a, 1.0)) return mul(a, div_safe(constant(1.0), b));
      break;
    case Op::Neg:
      if (opof(a) == Op::Neg) return nodes_[a].a;
      if (opof(a) == Op::Sub) return sub(nodes_[a].b, nodes_[a].a);
      if (opof(a) == Op::Mul && is_constant(nodes_[a].a))
        return mul(constant(-nodes_[nodes_[a].a].value), nodes_[a].b);
      break;
    case Op::Sqrt:
      if (opof(a) == Op::Mul && nodes_[a].a == nodes_[a].b) return unary(Op::Abs, nodes_[a].a);
      break;
    case Op::Abs:
      if (nodes_[a].nonneg) return a;
      if (opof(a) == Op::Neg) return unary(Op::Abs, nodes_[a].a);
      break;
    case Op::Sign:
      if (opof(a) == Op::Neg) return neg(unary(Op::Sign, nodes_[a].a));
      break;
    case Op::Max:
    case Op::Min:
      if (a == b) return a;
      break;
    case Op::Le:
    case Op::Ge:
    case Op::Eq:
      if (a == b) return constant(1.0);
      break;
    case Op::Lt:
    case Op::Gt:
    case Op::Ne:
      if (a == b) return constant(0.0);
      break;
    case Op::IfElse:
      if (is_constant(a)) return nodes_[a].value != 0.0 ? b : c;
      if (b == c) return b;
      break;
    default:
      break;
  }
  done = false;
  return kNoNode;
}

NodeId Graph::intern(Op op, NodeId a, NodeId b, NodeId c, double value) {
  const Key key{op, a, b, c, std::bit_cast<std::uint64_t>(value)};
  if (auto it = memo_.find(key); it != memo_.end()) return it->second;
  if (nodes_.size() >= max_nodes_) {
    throw GraphLimitError("expression graph exceeds " + std::to_string(max_nodes_) + " nodes");
  }
  Node node{op, a, b, c, value, false};
  auto nn = [this](NodeId id) { return nodes_[id].nonneg; };
  switch (op) {
    case Op::Const:
      node.nonneg = value >= 0.0;
      break;
    case Op::Mul:
      node.nonneg = (a == b) || (nn(a) && nn(b));
      break;
    case Op::Add:
    case Op::Div:
    case Op::DivSafe:
    case Op::Min:
      node.nonneg = nn(a) && nn(b);
      break;
    case Op::Max:
      node.nonneg = nn(a) || nn(b);
      break;
    case Op::Sqrt:
    case Op::Exp:
    case Op::Abs:
    case Op::Lt:
    case Op::Le:
    case Op::Gt:
    case Op::Ge:
    case Op::Eq:
    case Op::Ne:
      node.nonneg = true;
      break;
    case Op::PowC:
      node.nonneg = nn(a) || (std::fmod(value, 2.0) == 0.0);
      break;
    case Op::IfElse:
      node.nonneg = nn(b) && nn(c);
      break;
    default:
      break;
  }
  const auto id = static_cast<NodeId>(nodes_.size());
  nodes_.push_back(node);
  memo_.emplace(key, id);
  return id;
}

std::vector<char> Graph::reachable(std::span<const NodeId> roots) const {
  NodeId top = 0;
  for (NodeId r : roots) top = std::max(top, r + 1);
  std::vector<char> mark(top, 0);
  std::vector<NodeId> stack(roots.begin(), roots.end());
  while (!stack.empty()) {
    const NodeId id = stack.back();
    stack.pop_back();
    if (mark[id]) continue;
    mark[id] = 1;
    const Node& n = nodes_[id];
    const int k = arity(n.op);
    if (k >= 1) stack.push_back(n.a);
    if (k >= 2) stack.push_back(n.b);
    if (k >= 3) stack.push_back(n.c);
  }
  return mark;
}

std::vector<std::uint32_t> Graph::inputs_of(NodeId id) const {
  const NodeId roots[] = {id};
  const auto mark = reachable(roots);
  std::vector<std::uint32_t> out;
  for (NodeId i = 0; i < mark.size(); ++i)
    if (mark[i] && nodes_[i].op == Op::Input)
      out.push_back(static_cast<std::uint32_t>(nodes_[i].value));
  std::sort(out.begin(), out.end());
  return out;
}

double Graph::evaluate(NodeId id, std::span<const double> inputs) const {
  const NodeId roots[] = {id};
  const auto mark = reachable(roots);
  std::vector<double> v(mark.size(), 0.0);
  for (NodeId i = 0; i < mark.size(); ++i) {
    if (!mark[i]) continue;
    const Node& n = nodes_[i];
    if (n.op == Op::Input) {
      const auto k = static_cast<std::size_t>(n.value);
      v[i] = k < inputs.size() ? inputs[k] : std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    const int k = arity(n.op);
    v[i] =
        apply(n.op, k >= 1 ? v[n.a] : 0.0, k >= 2 ? v[n.b] : 0.0, k >= 3 ? v[n.c] : 0.0, n.value);
  }
  return v[id];
}

std::string Graph::to_string(NodeId id) const {
  std::function<std::string(NodeId, int)> rec = [&](NodeId i, int depth) -> std::string {
    if (depth > 40) return "...";
    const Node& n = nodes_[i];
    std::ostringstream s;
    switch (n.op) {
      case Op::Const:
        s << n.value;
        return s.str();
      case Op::Input:
        s << "in" << static_cast<std::uint32_t>(n.value);
        return s.str();
      case Op::Add:
        return "(" + rec(n.a, depth + 1) + " + " + rec(n.b, depth + 1) + ")";
      case Op::Sub:
        return "(" + rec(n.a, depth + 1) + " - " + rec(n.b, depth + 1) + ")";
      case Op::Mul:
        return "(" + rec(n.a, depth + 1) + " * " + rec(n.b, depth + 1) + ")";
      case Op::Div:
        return "(" + rec(n.a, depth + 1) + " / " + rec(n.b, depth + 1) + ")";
      case Op::Neg:
        return "-" + rec(n.a, depth + 1);
      case Op::PowC:
        s << "(" << rec(n.a, depth + 1) << " ** " << n.value << ")";
        return s.str();
      default:
        break;
    }
    std::string out = std::string(op_name(n.op)) + "(";
    const int k = arity(n.op);
    if (k >= 1) out += rec(n.a, depth + 1);
    if (k >= 2) out += ", " + rec(n.b, depth + 1);
    if (k >= 3) out += ", " + rec(n.c, depth + 1);
    return out + ")";
  };
  return rec(id, 0);
}

}  // namespace narrate::symbolic
