#pragma once
// Shared fixtures for the dialect tests: the paper's scenes and small evaluation helpers.

#include <string>
#include <vector>

#include "narrate/dialect/formulation.hpp"

namespace narrate::testing {

/// Single arm at (0.3, 0.1, 0.2), psi 0.1, and the four cubes of the Stack task.
inline SceneState cube_scene() {
  SceneState s;
  s.t = 1.5;
  ArmState arm;
  arm.position = {0.3, 0.1, 0.2};
  arm.psi = 0.1;
  arm.x0 = {0.35, 0.0, 0.3};
  arm.velocity = {0.01, -0.02, 0.03};
  s.arms.push_back(arm);
  auto cube = [&](const char* name, double x, double y) {
    ObjectState o;
    o.name = name;
    o.position = {x, y, 0.02};
    o.size = 0.04;
    o.psi = 0.2;
    s.objects.push_back(o);
  };
  cube("blue_cube", 0.5, 0.0);
  cube("red_cube", 0.45, 0.15);
  cube("green_cube", 0.55, -0.15);
  cube("orange_cube", 0.4, -0.1);
  return s;
}

/// Two arms and the Cook Steak objects.
inline SceneState steak_scene() {
  SceneState s;
  ArmState left, right;
  left.name = "left";
  left.position = {0.5, 0.3, 0.2};
  left.x0 = left.position;
  right.name = "right";
  right.position = {0.5, -0.3, 0.2};
  right.x0 = right.position;
  s.arms = {left, right};
  auto obj = [&](const char* name, Vec3 p, double size) {
    ObjectState o;
    o.name = name;
    o.position = p;
    o.size = size;
    s.objects.push_back(o);
  };
  obj("pan", {0.5, 0.0, 0.03}, 0.24);
  obj("stove", {0.6, 0.25, 0.02}, 0.2);
  obj("steak", {0.4, -0.2, 0.01}, 0.1);
  return s;
}

inline dialect::OdAnswer objective_only(const std::string& objective) {
  dialect::OdAnswer a;
  a.objective = objective;
  return a;
}

/// Values of a scalar node at the scene's current state.
inline double eval_node(const dialect::Formulation& f, symbolic::NodeId id, const SceneState& s) {
  std::vector<double> in(f.layout.size());
  f.layout.fill(s, in);
  return f.graph->evaluate(id, in);
}

/// Compiles `expr` as an objective in `scene` and evaluates it.
inline double eval_expr(const std::string& expr, const SceneState& scene = cube_scene()) {
  const auto f = dialect::compile(objective_only(expr), dialect::Environment::from_scene(scene));
  return eval_node(f, f.objective, scene);
}

/// Compiles `expr` (scalar or vector) and evaluates each element, as objectives `(expr)[i]`.
inline std::vector<double> eval_vector(const std::string& expr,
                                       const SceneState& scene = cube_scene()) {
  std::vector<double> out;
  for (int i = 0; i < 64; ++i) {
    try {
      out.push_back(eval_expr("(" + expr + ")[" + std::to_string(i) + "]", scene));
    } catch (const dialect::DialectError&) {
      break;
    }
  }
  return out;
}

/// The error text compile() gives for an objective, or "" when it compiles.
inline std::string objective_error(const std::string& expr,
                                   const SceneState& scene = cube_scene()) {
  try {
    dialect::compile(objective_only(expr), dialect::Environment::from_scene(scene));
  } catch (const dialect::DialectError& e) {
    return e.what();
  }
  return {};
}

}  // namespace narrate::testing
