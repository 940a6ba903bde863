#include "narrate/mpc/stage_program.hpp"

#include <algorithm>
#include <unordered_map>

namespace narrate::mpc {

using dialect::SymbolRole;
using symbolic::NodeId;

StageProgram::StageProgram(const dialect::Formulation& f, const std::vector<std::string>& arms,
                           const StageOptions& options)
    : arms_(arms), layout_(f.layout) {
  symbolic::Graph g = *f.graph;  // our own copy: substitution and derivatives extend it
  std::uint32_t next = layout_.size();
  if (const auto* t = layout_.find(SymbolRole::Time, ""))
    time_input_ = t->offset;
  else
    time_input_ = next++;  // unused slot, so callers can always write t

  std::vector<NodeId> roots = {f.objective};
  struct Pending {
    const dialect::Constraint* constraint;
    int element;
  };
  std::vector<Pending> eqs, ineqs;
  if (!options.objective_only) {
    for (const auto& c : f.equalities)
      for (std::size_t e = 0; e < c.elements.size(); ++e) {
        roots.push_back(c.elements[e]);
        eqs.push_back({&c, static_cast<int>(e)});
      }
    for (const auto& c : f.inequalities)
      for (std::size_t e = 0; e < c.elements.size(); ++e) {
        roots.push_back(c.elements[e]);
        ineqs.push_back({&c, static_cast<int>(e)});
      }
  }

  // Decision variables of the current stage: every arm's position and yaw.
  for (int a = 0; a < static_cast<int>(arms_.size()); ++a) {
    const auto* pos = layout_.find(SymbolRole::Position, arms_[a]);
    const auto* yaw = layout_.find(SymbolRole::Yaw, arms_[a]);
    if (pos)
      for (int c = 0; c < 3; ++c) {
        vars_.push_back({a, c, false});
        var_inputs_.push_back(pos->offset + c);
      }
    if (yaw) {
      vars_.push_back({a, 3, false});
      var_inputs_.push_back(yaw->offset);
    }
  }

  // dx = (x_k - x_{k-1}) / dt: the previous stage's position becomes a variable too.
  std::unordered_map<std::uint32_t, NodeId> velocity;
  {
    std::vector<char> used(layout_.size(), 0);
    const auto mark = g.reachable(roots);
    for (NodeId id = 0; id < mark.size(); ++id)
      if (mark[id] && g[id].op == symbolic::Op::Input) {
        const auto in = static_cast<std::uint32_t>(g[id].value);
        if (in < used.size()) used[in] = 1;
      }
    for (int a = 0; a < static_cast<int>(arms_.size()); ++a) {
      const auto* vel = layout_.find(SymbolRole::Velocity, arms_[a]);
      const auto* pos = layout_.find(SymbolRole::Position, arms_[a]);
      if (!vel || !pos) continue;
      bool any = false;
      for (std::uint32_t c = 0; c < 3; ++c) any = any || used[vel->offset + c];
      if (!any) continue;
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t prev = next++;
        vars_.push_back({a, c, true});
        var_inputs_.push_back(prev);
        velocity[vel->offset + c] =
            g.mul(g.constant(1.0 / options.dt), g.sub(g.input(pos->offset + c), g.input(prev)));
      }
    }
  }
  if (!velocity.empty()) roots = g.substitute(roots, velocity);

  std::vector<NodeId> functions = {roots[0]};
  for (std::size_t i = 0; i < eqs.size(); ++i) {
    functions.push_back(roots[1 + i]);
    eq_origin_.push_back({eqs[i].constraint->field, eqs[i].element, -1});
  }

  // Collision-style inequalities hold at every gripper point, for every combination of points
  // of the arms whose positions enter the distance.
  const int points = static_cast<int>(options.gripper_points.size());
  std::vector<NodeId> ineq_nodes;
  for (std::size_t i = 0; i < ineqs.size(); ++i) {
    const NodeId node = roots[1 + eqs.size() + i];
    const auto& c = *ineqs[i].constraint;
    if (c.collision_arms.empty() || points <= 1) {
      ineq_nodes.push_back(node);
      ineq_origin_.push_back({c.field, ineqs[i].element, -1});
      continue;
    }
    std::vector<std::pair<const dialect::Symbol*, const dialect::Symbol*>> arm_symbols;
    for (const auto& arm : c.collision_arms)
      arm_symbols.emplace_back(layout_.find(SymbolRole::Position, arm),
                               layout_.find(SymbolRole::Yaw, arm));
    int combinations = 1;
    for (std::size_t k = 0; k < arm_symbols.size(); ++k) combinations *= points;
    for (int combo = 0; combo < combinations; ++combo) {
      std::unordered_map<std::uint32_t, NodeId> moved;
      int rest = combo;
      for (const auto& [pos, yaw] : arm_symbols) {
        const Eigen::Vector3d& o = options.gripper_points[rest % points];
        rest /= points;
        if (o.isZero()) continue;
        const NodeId cy = g.unary(symbolic::Op::Cos, g.input(yaw->offset));
        const NodeId sy = g.unary(symbolic::Op::Sin, g.input(yaw->offset));
        const NodeId ox = g.constant(o.x()), oy = g.constant(o.y());
        const NodeId dx = g.sub(g.mul(cy, ox), g.mul(sy, oy));
        const NodeId dy = g.add(g.mul(sy, ox), g.mul(cy, oy));
        moved[pos->offset + 0] = g.add(g.input(pos->offset + 0), dx);
        moved[pos->offset + 1] = g.add(g.input(pos->offset + 1), dy);
        moved[pos->offset + 2] = g.add(g.input(pos->offset + 2), g.constant(o.z()));
      }
      const NodeId one[] = {node};
      ineq_nodes.push_back(moved.empty() ? node : g.substitute(one, moved)[0]);
      ineq_origin_.push_back({c.field, ineqs[i].element, combo});
    }
  }
  functions.insert(functions.end(), ineq_nodes.begin(), ineq_nodes.end());

  std::vector<NodeId> var_nodes;
  for (std::uint32_t in : var_inputs_) var_nodes.push_back(g.input(in));

  // Values and first derivatives.
  std::vector<NodeId> first_outputs = functions;
  for (int fn = 0; fn < static_cast<int>(functions.size()); ++fn) {
    const auto grad = g.gradient(functions[fn], var_nodes);
    for (int v = 0; v < static_cast<int>(grad.size()); ++v) {
      if (g.is_constant(grad[v], 0.0)) continue;
      jac_.push_back({fn, v});
      first_outputs.push_back(grad[v]);
    }
  }

  // Hessian of the stage Lagrangian sigma * c + sum lambda_i * f_i, multipliers as inputs.
  sigma_input_ = next++;
  lambda_input_ = next;
  next += static_cast<std::uint32_t>(functions.size() - 1);
  NodeId lagrangian = g.mul(g.input(sigma_input_), functions[0]);
  for (std::size_t i = 1; i < functions.size(); ++i)
    lagrangian = g.add(lagrangian, g.mul(g.input(lambda_input_ + static_cast<std::uint32_t>(i - 1)),
                                         functions[i]));
  std::vector<NodeId> second_outputs;
  for (const auto& e : g.hessian_lower(lagrangian, var_nodes)) {
    hess_.push_back({static_cast<int>(e.row), static_cast<int>(e.col)});
    second_outputs.push_back(e.node);
  }
  num_inputs_ = next;

  values_ = std::make_shared<symbolic::Tape>(g, functions, num_inputs_);
  first_ = std::make_shared<symbolic::Tape>(g, first_outputs, num_inputs_);
  second_ = std::make_shared<symbolic::Tape>(g, second_outputs, num_inputs_);
}

}  // namespace narrate::mpc
