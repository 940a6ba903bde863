#pragma once
// Compiling an OD answer: the names it may use, the input layout of the compiled functions, and
// the result, one expression graph holding the objective and every scalar constraint.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/dialect/diagnostic.hpp"
#include "narrate/dialect/od_answer.hpp"
#include "narrate/symbolic/graph.hpp"

namespace narrate::dialect {

/// Bounds on the work one OD answer may cause, so hostile input cannot exhaust memory or time.
struct Limits {
  std::size_t max_answer_chars = 64 * 1024;
  std::size_t max_expression_chars = 4096;
  int max_nesting_depth = 48;
  std::size_t max_constraints_per_list = 64;
  std::size_t max_scalar_constraints = 256;
  std::size_t max_vector_size = 64;
  std::size_t max_graph_nodes = 200000;
};

/// The names an OD answer may use: the arms ("" or "left"/"right") and the scene's objects.
struct Environment {
  std::vector<std::string> arms;
  std::vector<std::string> objects;
  /// Accept any `<name>.<attribute>` as an object and any arm naming (checking without a scene).
  bool infer_objects = false;

  static Environment from_scene(const SceneState& scene);
};

/// What an input of the compiled functions stands for.
enum class SymbolRole : std::uint8_t {
  Position,         ///< x, x_left, ...: decision variable (3)
  Yaw,              ///< psi: decision variable (1)
  Velocity,         ///< dx: decision variable (3), the MPC's input u
  InitialPosition,  ///< x0: parameter (3)
  Time,             ///< t: parameter (1)
  ObjectPosition,   ///< <object>.position: parameter (3)
  ObjectSize,       ///< <object>.size: parameter (1)
  ObjectYaw,        ///< <object>.psi: parameter (1)
};

/// A named input: `offset` is its first input index, `size` its number of scalars.
struct Symbol {
  std::string name;  ///< as written in the dialect: "x_left", "blue_cube.position", "t"
  SymbolRole role;
  std::string owner;  ///< the arm or object it belongs to ("" for t and the single arm)
  std::uint32_t offset = 0;
  std::uint32_t size = 1;
  bool decision = false;  ///< a decision variable (else a parameter)
};

/// The inputs of a formulation's functions, in index order.
class InputLayout {
 public:
  const std::vector<Symbol>& symbols() const { return symbols_; }
  std::uint32_t size() const { return size_; }
  const Symbol* find(std::string_view name) const;
  const Symbol* find(SymbolRole role, std::string_view owner) const;
  const Symbol& add(std::string name, SymbolRole role, std::string owner, std::uint32_t size);
  /// Writes the scene's values into `inputs` (size()); throws InputError for a missing arm or
  /// object, naming it.
  void fill(const SceneState& scene, std::span<double> inputs) const;

 private:
  std::vector<Symbol> symbols_;
  std::uint32_t size_ = 0;
};

/// One constraint as written (possibly vector-valued) and its scalar elements.
struct Constraint {
  std::string field;  ///< "equality_constraints[0]", ...
  std::string text;
  std::vector<symbolic::NodeId> elements;
  /// Arms whose gripper position enters a distance (norm, sumsqr) here: a collision-style
  /// inequality that the MPC evaluates at several gripper points.
  std::vector<std::string> collision_arms;
  /// Decision variables it depends on; empty means it is constant, which compile() rejects.
  std::vector<std::uint32_t> inputs;
};

/// A checked and compiled OD answer.
struct Formulation {
  std::shared_ptr<symbolic::Graph> graph;
  InputLayout layout;
  symbolic::NodeId objective = symbolic::kNoNode;
  std::vector<Constraint> equalities;
  std::vector<Constraint> inequalities;
  std::vector<std::string> arms;          ///< arms referenced by any field
  std::vector<std::string> objects_used;  ///< objects referenced by any field
  OdAnswer answer;

  std::size_t scalar_equalities() const;
  std::size_t scalar_inequalities() const;
};

/// Parses, checks and compiles an OD answer; throws DialectError listing every problem.
Formulation compile(const OdAnswer& answer, const Environment& env, const Limits& limits = {});

/// How many times compile() was called in this process (the tests of the episode's
/// compile-once path count with it).
std::uint64_t compile_count();

/// Checks only the syntax and size limits of every field, with no scene (a plan file is checked
/// when it is loaded, its names when each step starts); throws DialectError listing every problem.
void check_syntax(const OdAnswer& answer, const Limits& limits = {});

}  // namespace narrate::dialect
