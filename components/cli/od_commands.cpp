// narrate od check | od eval: validate an OD answer, evaluate it on a scene.

#include <algorithm>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "narrate/core/scene_json.hpp"
#include "narrate/dialect/formulation.hpp"
#include "narrate/symbolic/tape.hpp"

namespace narrate::cli {
namespace {

using nlohmann::json;

std::string read_input(const std::string& path) {
  if (path == "-") return std::string(std::istreambuf_iterator<char>(std::cin), {});
  return read_text_file(path);
}

void print_diagnostics(const dialect::DialectError& e, const std::string& file) {
  for (const auto& d : e.diagnostics()) std::cerr << file << ": " << d.to_string() << "\n";
}

int od_check(const std::vector<std::string>& args) {
  std::string file, scene_path;
  bool as_json = false;
  ArgParser p("od check",
              "Validates an OD answer (JSON, possibly inside prose or a ```json fence).\n"
              "Prints `ok` and the constraint counts, or every error; exit 0 / 2.\n"
              "Without --scene, any `<object>.<attribute>` is accepted.");
  p.positional("FILE", "the OD answer (- for standard input)", &file);
  p.option("--scene", "SCENE.json", "check names against this scene's robots and objects",
           &scene_path);
  p.flag("--json", "print the result as one JSON object", &as_json);
  if (!p.parse(args)) return kExitOk;

  dialect::Environment env;
  if (!scene_path.empty()) {
    env =
        dialect::Environment::from_scene(parse_scene_json(read_text_file(scene_path), scene_path));
  } else {
    env.infer_objects = true;
  }
  try {
    const auto answer = dialect::parse_od_answer(read_input(file));
    const auto f = dialect::compile(answer, env);
    std::vector<std::string> collision;
    std::size_t collision_scalars = 0;
    for (const auto& c : f.inequalities)
      if (!c.collision_arms.empty()) {
        collision.push_back(c.field);
        collision_scalars += c.elements.size();
      }
    if (as_json) {
      json j{{"ok", true},
             {"equality_constraints", f.equalities.size()},
             {"equality_scalars", f.scalar_equalities()},
             {"inequality_constraints", f.inequalities.size()},
             {"inequality_scalars", f.scalar_inequalities()},
             {"collision_style", collision},
             {"arms", f.arms},
             {"objects", f.objects_used}};
      std::cout << j.dump() << "\n";
      return kExitOk;
    }
    std::cout << "ok\n"
              << "objective: 1\n"
              << "equality_constraints: " << f.equalities.size() << " (" << f.scalar_equalities()
              << " scalar)\n"
              << "inequality_constraints: " << f.inequalities.size() << " ("
              << f.scalar_inequalities() << " scalar, " << collision_scalars
              << " collision-style, evaluated at the gripper points)\n";
    std::string arms, objects;
    for (const auto& a : f.arms)
      arms += (arms.empty() ? "" : ", ") + (a.empty() ? "single arm" : a);
    for (const auto& o : f.objects_used) objects += (objects.empty() ? "" : ", ") + o;
    std::cout << "arms: " << (arms.empty() ? "none" : arms) << "\n"
              << "objects: " << (objects.empty() ? "none" : objects) << "\n";
    return kExitOk;
  } catch (const dialect::DialectError& e) {
    if (as_json) {
      json errors = json::array();
      for (const auto& d : e.diagnostics())
        errors.push_back({{"field", d.field},
                          {"column", d.column},
                          {"message", d.message},
                          {"hint", d.hint},
                          {"text", d.to_string()}});
      std::cout << json{{"ok", false}, {"errors", errors}}.dump() << "\n";
    }
    print_diagnostics(e, file);
    return kExitBadInput;
  }
}

int od_eval(const std::vector<std::string>& args) {
  std::string scene_path, od_path;
  bool with_grad = false;
  ArgParser p("od eval",
              "Evaluates an OD answer at the robots' current state (decision variables = the\n"
              "state in SCENE.json) and prints JSON: objective value, each constraint's values\n"
              "(one per element) and, with --grad, gradients by decision variable name.");
  p.option("--scene", "SCENE.json", "robots and objects", &scene_path);
  p.option("--od", "OD.json", "the OD answer (- for standard input)", &od_path);
  p.flag("--grad", "add gradients w.r.t. every decision variable", &with_grad);
  p.require("--scene");
  p.require("--od");
  if (!p.parse(args)) return kExitOk;

  const SceneState scene = parse_scene_json(read_text_file(scene_path), scene_path);
  try {
    const auto answer = dialect::parse_od_answer(read_input(od_path));
    const auto f = dialect::compile(answer, dialect::Environment::from_scene(scene));
    auto& g = *f.graph;

    // Decision variables reported by name: every arm's x and psi, and dx where used.
    struct Var {
      std::string name;
      std::vector<symbolic::NodeId> nodes;
      bool vector;
    };
    std::vector<Var> vars;
    std::vector<symbolic::NodeId> wrt;
    for (const auto& s : f.layout.symbols()) {
      if (!s.decision) continue;
      if (s.role == dialect::SymbolRole::Velocity) {
        bool used = false;
        for (std::uint32_t i = 0; i < s.size; ++i) {
          auto dep = [&](symbolic::NodeId n) {
            const auto in = g.inputs_of(n);
            return std::count(in.begin(), in.end(), s.offset + i) > 0;
          };
          used |= dep(f.objective);
          for (const auto* list : {&f.equalities, &f.inequalities})
            for (const auto& c : *list)
              for (auto e : c.elements) used |= dep(e);
        }
        if (!used) continue;
      }
      Var v{s.name, {}, s.size > 1};
      for (std::uint32_t i = 0; i < s.size; ++i) {
        v.nodes.push_back(g.input(s.offset + i));
        wrt.push_back(g.input(s.offset + i));
      }
      vars.push_back(std::move(v));
    }

    // Every value and gradient entry goes into one tape, evaluated once.
    std::vector<symbolic::NodeId> outputs;
    auto add_function = [&](symbolic::NodeId fn) {
      outputs.push_back(fn);
      if (with_grad) {
        const auto grad = g.gradient(fn, wrt);
        outputs.insert(outputs.end(), grad.begin(), grad.end());
      }
    };
    add_function(f.objective);
    for (const auto* list : {&f.equalities, &f.inequalities})
      for (const auto& c : *list)
        for (auto e : c.elements) add_function(e);
    auto tape = std::make_shared<symbolic::Tape>(g, outputs, f.layout.size());
    symbolic::Evaluator ev(tape, 1);
    std::vector<double> in(f.layout.size());
    f.layout.fill(scene, in);
    for (std::uint32_t i = 0; i < in.size(); ++i) ev.input(i)[0] = in[i];
    ev.run();

    std::uint32_t k = 0;
    auto read_function = [&](json& value_out, json* grad_out) {
      value_out = ev.output(k++)[0];
      if (!with_grad) return;
      json grad = json::object();
      for (const auto& v : vars) {
        if (v.vector) {
          json arr = json::array();
          for (std::size_t i = 0; i < v.nodes.size(); ++i) arr.push_back(ev.output(k++)[0]);
          grad[v.name] = arr;
        } else {
          grad[v.name] = ev.output(k++)[0];
        }
      }
      *grad_out = grad;
    };
    json out;
    json obj = json::object();
    json value, grad;
    read_function(value, &grad);
    obj["value"] = value;
    if (with_grad) obj["grad"] = grad;
    out["objective"] = obj;
    for (const auto* list : {&f.equalities, &f.inequalities}) {
      json arr = json::array();
      for (const auto& c : *list) {
        json entry{{"value", json::array()}};
        if (with_grad) entry["grad"] = json::array();
        for (std::size_t e = 0; e < c.elements.size(); ++e) {
          read_function(value, &grad);
          entry["value"].push_back(value);
          if (with_grad) entry["grad"].push_back(grad);
        }
        arr.push_back(entry);
      }
      out[list == &f.equalities ? "equality_constraints" : "inequality_constraints"] = arr;
    }
    std::cout << out.dump() << "\n";
    return kExitOk;
  } catch (const dialect::DialectError& e) {
    print_diagnostics(e, od_path);
    return kExitBadInput;
  }
}

}  // namespace

void register_od_commands(Registry& registry) {
  registry.add(
      {{"od", "check"}, "validate an OD answer; print ok and counts, or the errors", od_check});
  registry.add({{"od", "eval"}, "evaluate an OD answer (and gradients) on a scene", od_eval});
}

}  // namespace narrate::cli
