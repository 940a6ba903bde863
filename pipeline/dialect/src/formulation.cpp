#include "narrate/dialect/formulation.hpp"

#include <algorithm>
#include <atomic>
#include <set>

#include "lower.hpp"
#include "syntax.hpp"

namespace narrate::dialect {

Environment Environment::from_scene(const SceneState& scene) {
  Environment env;
  env.arms = scene.arm_names();
  env.objects = scene.object_names();
  return env;
}

const Symbol* InputLayout::find(std::string_view name) const {
  for (const auto& s : symbols_)
    if (s.name == name) return &s;
  return nullptr;
}

const Symbol* InputLayout::find(SymbolRole role, std::string_view owner) const {
  for (const auto& s : symbols_)
    if (s.role == role && s.owner == owner) return &s;
  return nullptr;
}

const Symbol& InputLayout::add(std::string name, SymbolRole role, std::string owner,
                               std::uint32_t size) {
  const bool decision =
      role == SymbolRole::Position || role == SymbolRole::Yaw || role == SymbolRole::Velocity;
  symbols_.push_back(Symbol{std::move(name), role, std::move(owner), size_, size, decision});
  size_ += size;
  return symbols_.back();
}

void InputLayout::fill(const SceneState& scene, std::span<double> in) const {
  if (in.size() < size_) throw std::invalid_argument("InputLayout::fill: input span too small");
  for (const auto& s : symbols_) {
    auto put3 = [&](const Vec3& v) {
      for (int i = 0; i < 3; ++i) in[s.offset + i] = v[i];
    };
    switch (s.role) {
      case SymbolRole::Position:
      case SymbolRole::Yaw:
      case SymbolRole::Velocity:
      case SymbolRole::InitialPosition: {
        const ArmState* arm = scene.arm(s.owner);
        if (!arm)
          throw InputError("the formulation uses `" + s.name + "` but the scene has no robot \"" +
                           s.owner + "\"");
        if (s.role == SymbolRole::Position)
          put3(arm->position);
        else if (s.role == SymbolRole::Yaw)
          in[s.offset] = arm->psi;
        else if (s.role == SymbolRole::Velocity)
          put3(arm->velocity);
        else
          put3(arm->x0);
        break;
      }
      case SymbolRole::Time:
        in[s.offset] = scene.t;
        break;
      case SymbolRole::ObjectPosition:
      case SymbolRole::ObjectSize:
      case SymbolRole::ObjectYaw: {
        const ObjectState* o = scene.object(s.owner);
        if (!o)
          throw InputError("the formulation uses `" + s.name + "` but the scene has no object `" +
                           s.owner + "`");
        if (s.role == SymbolRole::ObjectPosition)
          put3(o->position);
        else if (s.role == SymbolRole::ObjectSize)
          in[s.offset] = o->size;
        else
          in[s.offset] = o->psi;
        break;
      }
    }
  }
}

std::size_t Formulation::scalar_equalities() const {
  std::size_t n = 0;
  for (const auto& c : equalities) n += c.elements.size();
  return n;
}

std::size_t Formulation::scalar_inequalities() const {
  std::size_t n = 0;
  for (const auto& c : inequalities) n += c.elements.size();
  return n;
}

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// The per-list constraint counts of an answer, checked before anything is parsed.
void check_counts(const OdAnswer& answer, const Limits& limits, std::vector<Diagnostic>& diags) {
  for (const auto* list : {&answer.equality_constraints, &answer.inequality_constraints}) {
    if (list->size() > limits.max_constraints_per_list) {
      diags.push_back(
          {list == &answer.equality_constraints ? "equality_constraints" : "inequality_constraints",
           0,
           "has " + std::to_string(list->size()) + " constraints; the limit is " +
               std::to_string(limits.max_constraints_per_list),
           ""});
    }
  }
}

// Parses one field; null (and a diagnostic) when it is empty, too long or not an expression.
std::unique_ptr<Ast> parse_field(const std::string& field, const std::string& text,
                                 const Limits& limits, std::vector<Diagnostic>& diags) {
  if (trim(text).empty()) {
    diags.push_back(
        {field, 0, "is empty", "expected an expression, e.g. ca.norm_2(x - red_cube.position)"});
    return nullptr;
  }
  if (text.size() > limits.max_expression_chars) {
    diags.push_back({field, 0,
                     "expression is " + std::to_string(text.size()) +
                         " characters long; the limit is " +
                         std::to_string(limits.max_expression_chars),
                     ""});
    return nullptr;
  }
  try {
    return parse_expression(text, limits.max_nesting_depth);
  } catch (const SyntaxError& e) {
    diags.push_back({field, e.col, e.message, e.hint});
  }
  return nullptr;
}

std::atomic<std::uint64_t> g_compiles{0};

}  // namespace

std::uint64_t compile_count() { return g_compiles.load(); }

Formulation compile(const OdAnswer& answer, const Environment& env, const Limits& limits) {
  g_compiles.fetch_add(1);
  Formulation f;
  f.answer = answer;
  f.graph = std::make_shared<symbolic::Graph>(limits.max_graph_nodes);
  std::vector<Diagnostic> diags;

  if (!env.infer_objects && env.arms.empty())
    diags.push_back({"scene", 0, "no robot to formulate for", ""});

  Lowerer lowerer(*f.graph, f.layout, env, limits);
  if (!env.infer_objects) {
    // Fixed layout: every arm, then t, then every object, in scene order.
    for (const auto& a : env.arms) lowerer.declare_arm(a);
    lowerer.declare_time();
    for (const auto& o : env.objects) lowerer.declare_object(o);
  }

  check_counts(answer, limits, diags);
  if (!diags.empty()) throw DialectError(diags);

  // Lowers one field; returns false (and records a diagnostic) when it is rejected.
  auto lower_field = [&](const std::string& field, const std::string& text, Value& out) {
    const auto ast = parse_field(field, text, limits, diags);
    if (!ast) return false;
    try {
      lowerer.begin_field();
      out = lowerer.lower(*ast);
      return true;
    } catch (const SemanticError& e) {
      diags.push_back({field, e.col, e.message, e.hint});
    } catch (const symbolic::GraphLimitError&) {
      diags.push_back({field, 0, "the expression is too complex",
                       "more than " + std::to_string(limits.max_graph_nodes) + " graph nodes"});
    }
    return false;
  };

  auto depends_on_decision = [&](symbolic::NodeId id, std::vector<std::uint32_t>& inputs) {
    inputs.clear();
    for (std::uint32_t in : f.graph->inputs_of(id))
      for (const auto& s : f.layout.symbols())
        if (s.decision && in >= s.offset && in < s.offset + s.size) inputs.push_back(in);
    return !inputs.empty();
  };

  Value objective;
  if (lower_field("objective", answer.objective, objective)) {
    if (objective.size() != 1) {
      diags.push_back(
          {"objective", 0,
           "must be a scalar, found a vector of size " + std::to_string(objective.size()),
           "did you mean ca.sumsqr(...) or ca.norm_2(...)?"});
    } else {
      f.objective = objective.e[0];
    }
  }

  auto lower_constraints = [&](const std::vector<std::string>& texts, const char* key,
                               std::vector<Constraint>& out) {
    for (std::size_t i = 0; i < texts.size(); ++i) {
      const std::string field = std::string(key) + "[" + std::to_string(i) + "]";
      Value v;
      if (!lower_field(field, texts[i], v)) continue;
      Constraint c;
      c.field = field;
      c.text = texts[i];
      c.elements = v.e;
      c.collision_arms.assign(lowerer.collision_arms().begin(), lowerer.collision_arms().end());
      bool ok = true;
      std::vector<std::uint32_t> inputs;
      for (std::size_t k = 0; k < v.e.size(); ++k) {
        if (!depends_on_decision(v.e[k], inputs)) {
          diags.push_back({field, 0,
                           v.e.size() == 1 ? std::string("does not depend on any decision variable")
                                           : "element " + std::to_string(k) +
                                                 " does not depend on any decision variable",
                           "a constraint must involve the robot (x, psi or dx); a constant one is "
                           "always or never satisfied"});
          ok = false;
          break;
        }
        c.inputs.insert(c.inputs.end(), inputs.begin(), inputs.end());
      }
      std::sort(c.inputs.begin(), c.inputs.end());
      c.inputs.erase(std::unique(c.inputs.begin(), c.inputs.end()), c.inputs.end());
      if (ok) out.push_back(std::move(c));
    }
  };
  lower_constraints(answer.equality_constraints, "equality_constraints", f.equalities);
  lower_constraints(answer.inequality_constraints, "inequality_constraints", f.inequalities);

  const std::size_t scalars = f.scalar_equalities() + f.scalar_inequalities();
  if (scalars > limits.max_scalar_constraints)
    diags.push_back({"answer", 0,
                     "has " + std::to_string(scalars) + " scalar constraints; the limit is " +
                         std::to_string(limits.max_scalar_constraints),
                     ""});

  f.arms.assign(lowerer.arms_used().begin(), lowerer.arms_used().end());
  f.objects_used.assign(lowerer.objects_used().begin(), lowerer.objects_used().end());
  if (env.infer_objects && lowerer.arms_used().count("") && f.arms.size() > 1)
    diags.push_back({"answer", 0, "mixes single-arm names (x, psi, dx, x0) with two-arm names",
                     "use x, psi for one arm, or x_left/x_right, psi_left/psi_right for two"});
  if (!diags.empty()) throw DialectError(std::move(diags));
  return f;
}

void check_syntax(const OdAnswer& answer, const Limits& limits) {
  std::vector<Diagnostic> diags;
  check_counts(answer, limits, diags);
  parse_field("objective", answer.objective, limits, diags);
  const auto lists = {std::pair{"equality_constraints", &answer.equality_constraints},
                      std::pair{"inequality_constraints", &answer.inequality_constraints}};
  for (const auto& [name, list] : lists)
    for (std::size_t i = 0; i < list->size() && i < limits.max_constraints_per_list; ++i)
      parse_field(std::string(name) + "[" + std::to_string(i) + "]", (*list)[i], limits, diags);
  if (!diags.empty()) throw DialectError(std::move(diags));
}

}  // namespace narrate::dialect
