// Exact symbolic derivatives. Reverse mode on the DAG: every node's adjoint is an expression of the
// same graph, so second derivatives are the gradient of a gradient and share all intermediates.
// At non-smooth points the rules pick a finite one-sided or zero (sub)gradient: d|a| = sign(a),
// d sqrt(s) = 0.5 / sqrt(s) or 0 at s = 0 (div_safe), max/min take the branch they return.

#include <cmath>

#include "narrate/symbolic/graph.hpp"

namespace narrate::symbolic {

std::vector<NodeId> Graph::gradient(NodeId f, std::span<const NodeId> wrt) {
  const NodeId roots[] = {f};
  const auto mark = reachable(roots);
  std::vector<NodeId> adj(static_cast<std::size_t>(f) + 1, kNoNode);
  adj[f] = constant(1.0);
  auto acc = [&](NodeId child, NodeId contribution) {
    if (is_constant(contribution, 0.0)) return;
    adj[child] = adj[child] == kNoNode ? contribution : add(adj[child], contribution);
  };
  const NodeId zero = constant(0.0);
  const NodeId one = constant(1.0);
  for (NodeId id = f + 1; id-- > 0;) {
    if (!mark[id] || adj[id] == kNoNode) continue;
    const Node n = nodes_[id];  // copy: building nodes may reallocate nodes_
    const NodeId g = adj[id];
    switch (n.op) {
      case Op::Const:
      case Op::Input:
      case Op::Sign:
      case Op::Lt:
      case Op::Le:
      case Op::Gt:
      case Op::Ge:
      case Op::Eq:
      case Op::Ne:
        break;
      case Op::Add:
        acc(n.a, g);
        acc(n.b, g);
        break;
      case Op::Sub:
        acc(n.a, g);
        acc(n.b, neg(g));
        break;
      case Op::Mul:
        if (n.a == n.b) {  // a * a: one contribution, not two equal ones
          acc(n.a, mul(constant(2.0), mul(g, n.a)));
          break;
        }
        acc(n.a, mul(g, n.b));
        acc(n.b, mul(g, n.a));
        break;
      case Op::Div:
        acc(n.a, div(g, n.b));
        acc(n.b, neg(div(mul(g, id), n.b)));
        break;
      case Op::DivSafe:
        acc(n.a, div_safe(g, n.b));
        acc(n.b, neg(div_safe(mul(g, id), n.b)));
        break;
      case Op::Neg:
        acc(n.a, neg(g));
        break;
      case Op::PowC: {
        const double e = n.value;
        const bool polynomial = e >= 1.0 || std::floor(e) == e;
        const NodeId d =
            polynomial ? mul(constant(e), powc(n.a, e - 1.0)) : mul(constant(e), div_safe(id, n.a));
        acc(n.a, mul(g, d));
        break;
      }
      case Op::Pow:
        acc(n.a, mul(g, mul(n.b, div_safe(id, n.a))));
        acc(n.b, mul(g, mul(id, unary(Op::Log, n.a))));
        break;
      case Op::Sqrt:
        acc(n.a, div_safe(mul(constant(0.5), g), id));
        break;
      case Op::Exp:
        acc(n.a, mul(g, id));
        break;
      case Op::Log:
        acc(n.a, div(g, n.a));
        break;
      case Op::Sin:
        acc(n.a, mul(g, unary(Op::Cos, n.a)));
        break;
      case Op::Cos:
        acc(n.a, neg(mul(g, unary(Op::Sin, n.a))));
        break;
      case Op::Tan:
        acc(n.a, mul(g, add(one, mul(id, id))));
        break;
      case Op::Atan2: {
        const NodeId r2 = add(mul(n.a, n.a), mul(n.b, n.b));
        acc(n.a, div_safe(mul(g, n.b), r2));
        acc(n.b, neg(div_safe(mul(g, n.a), r2)));
        break;
      }
      case Op::Abs:
        acc(n.a, mul(g, unary(Op::Sign, n.a)));
        break;
      case Op::Max:
      case Op::Min: {
        const NodeId pick_a = binary(n.op == Op::Max ? Op::Ge : Op::Le, n.a, n.b);
        acc(n.a, if_else(pick_a, g, zero));
        acc(n.b, if_else(pick_a, zero, g));
        break;
      }
      case Op::IfElse:
        acc(n.b, if_else(n.a, g, zero));
        acc(n.c, if_else(n.a, zero, g));
        break;
    }
  }
  std::vector<NodeId> out;
  out.reserve(wrt.size());
  for (NodeId w : wrt) out.push_back(w <= f && adj[w] != kNoNode ? adj[w] : zero);
  return out;
}

std::vector<HessianEntry> Graph::hessian_lower(NodeId f, std::span<const NodeId> wrt) {
  const std::vector<NodeId> g = gradient(f, wrt);
  std::vector<HessianEntry> out;
  for (std::uint32_t i = 0; i < g.size(); ++i) {
    if (is_constant(g[i])) continue;
    const std::vector<NodeId> row = gradient(g[i], wrt);
    for (std::uint32_t j = 0; j <= i; ++j)
      if (!is_constant(row[j], 0.0)) out.push_back({i, j, row[j]});
  }
  return out;
}

std::vector<NodeId> Graph::substitute(
    std::span<const NodeId> roots, const std::unordered_map<std::uint32_t, NodeId>& replacement) {
  const auto mark = reachable(roots);
  std::vector<NodeId> map(mark.size(), kNoNode);
  for (NodeId id = 0; id < mark.size(); ++id) {
    if (!mark[id]) continue;
    const Node n = nodes_[id];
    if (n.op == Op::Input) {
      const auto it = replacement.find(static_cast<std::uint32_t>(n.value));
      map[id] = it == replacement.end() ? id : it->second;
    } else if (n.op == Op::Const) {
      map[id] = id;
    } else {
      const int k = arity(n.op);
      map[id] =
          make(n.op, map[n.a], k >= 2 ? map[n.b] : kNoNode, k >= 3 ? map[n.c] : kNoNode, n.value);
    }
  }
  std::vector<NodeId> out;
  out.reserve(roots.size());
  for (NodeId r : roots) out.push_back(map[r]);
  return out;
}

}  // namespace narrate::symbolic
