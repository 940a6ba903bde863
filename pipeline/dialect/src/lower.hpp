#pragma once
// Internal: semantic analysis of one expression and its lowering into scalar graph nodes.

#include <set>
#include <string>
#include <vector>

#include "narrate/dialect/formulation.hpp"
#include "syntax.hpp"

namespace narrate::dialect {

/// A lowered value: a scalar or a vector of scalar nodes (NumPy semantics).
struct Value {
  std::vector<symbolic::NodeId> e;
  bool scalar = true;
  std::size_t size() const { return e.size(); }
};

/// A semantic error in one field: stops lowering of that field.
struct SemanticError {
  int col;
  std::string message;
  std::string hint;
};

/// Lowers expressions of one answer; remembers which arms/objects were used.
class Lowerer {
 public:
  Lowerer(symbolic::Graph& graph, InputLayout& layout, const Environment& env,
          const Limits& limits);

  /// Lowers a parsed expression; throws SemanticError. collision_arms() then tells which arms'
  /// positions entered a distance in it.
  Value lower(const Ast& ast);

  void begin_field() { collision_arms_.clear(); }
  const std::set<std::string>& collision_arms() const { return collision_arms_; }
  const std::set<std::string>& arms_used() const { return arms_used_; }
  const std::set<std::string>& objects_used() const { return objects_used_; }

  /// Declares every symbol of an arm / of an object (fixed layout order when the scene is known).
  void declare_arm(const std::string& arm);
  void declare_object(const std::string& object);
  void declare_time();

 private:
  using NodeId = symbolic::NodeId;
  Value value(const Ast& ast);
  Value name_value(const std::vector<std::string>& path, int head_col, int col);
  Value call(const Ast& ast);
  Value index(const Ast& ast);
  Value list(const Ast& ast);
  Value binary(const Ast& ast);
  Value compare(const Ast& ast);
  Value symbol(SymbolRole role, const std::string& owner, const std::string& name,
               std::uint32_t size);
  Value elementwise(const Value& a, const Value& b, int col, const char* verb, symbolic::Op op);
  long constant_integer(const Ast& ast, const char* what);
  void check(const Value& v, int col);
  void note_distance(const Value& arg);
  std::vector<std::string> value_names() const;
  bool is_arm_name(const std::string& name, std::string& base, std::string& arm) const;

  symbolic::Graph& g_;
  InputLayout& layout_;
  const Environment& env_;
  const Limits& limits_;
  std::set<std::string> collision_arms_, arms_used_, objects_used_;
};

}  // namespace narrate::dialect
