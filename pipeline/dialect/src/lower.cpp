#include "lower.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>

namespace narrate::dialect {
namespace {

using symbolic::NodeId;
using symbolic::Op;

enum class Fn {
  Norm2,
  Norm1,
  NormInf,
  SumSqr,
  Sum1,
  Dot,
  Cross,
  Vertcat,
  Sqrt,
  Exp,
  Log,
  Sin,
  Cos,
  Tan,
  Abs,
  Atan2,
  Max,
  Min,
  IfElse,
  Array,
  LinalgNorm,
};

const std::map<std::string, Fn>& functions() {
  static const std::map<std::string, Fn> f = {
      {"norm_2", Fn::Norm2},   {"norm_1", Fn::Norm1},    {"norm_inf", Fn::NormInf},
      {"sumsqr", Fn::SumSqr},  {"sum1", Fn::Sum1},       {"dot", Fn::Dot},
      {"cross", Fn::Cross},    {"vertcat", Fn::Vertcat}, {"sqrt", Fn::Sqrt},
      {"exp", Fn::Exp},        {"log", Fn::Log},         {"sin", Fn::Sin},
      {"cos", Fn::Cos},        {"tan", Fn::Tan},         {"fabs", Fn::Abs},
      {"abs", Fn::Abs},        {"atan2", Fn::Atan2},     {"fmax", Fn::Max},
      {"fmin", Fn::Min},       {"maximum", Fn::Max},     {"minimum", Fn::Min},
      {"if_else", Fn::IfElse}, {"array", Fn::Array}};
  return f;
}

std::vector<std::string> function_spellings() {
  std::vector<std::string> out;
  for (const auto& [name, fn] : functions()) {
    out.push_back("ca." + name);
    out.push_back("np." + name);
  }
  out.push_back("np.linalg.norm");
  return out;
}

std::string join_path(const std::vector<std::string>& p) {
  std::string s;
  for (const auto& part : p) s += (s.empty() ? "" : ".") + part;
  return s;
}

std::optional<std::vector<std::string>> path_of(const Ast& n) {
  if (n.kind == Ast::Kind::Name) return std::vector<std::string>{n.name};
  if (n.kind == Ast::Kind::Attribute) {
    auto base = path_of(*n.kids[0]);
    if (!base) return std::nullopt;
    base->push_back(n.name);
    return base;
  }
  return std::nullopt;
}

const char* role_base(SymbolRole r) {
  switch (r) {
    case SymbolRole::Position:
      return "x";
    case SymbolRole::Yaw:
      return "psi";
    case SymbolRole::Velocity:
      return "dx";
    case SymbolRole::InitialPosition:
      return "x0";
    default:
      return "";
  }
}

std::uint32_t role_size(SymbolRole r) {
  return (r == SymbolRole::Position || r == SymbolRole::Velocity ||
          r == SymbolRole::InitialPosition || r == SymbolRole::ObjectPosition)
             ? 3u
             : 1u;
}

const SymbolRole kArmRoles[] = {SymbolRole::Position, SymbolRole::Yaw, SymbolRole::Velocity,
                                SymbolRole::InitialPosition};

}  // namespace

Lowerer::Lowerer(symbolic::Graph& graph, InputLayout& layout, const Environment& env,
                 const Limits& limits)
    : g_(graph), layout_(layout), env_(env), limits_(limits) {}

void Lowerer::declare_arm(const std::string& arm) {
  for (SymbolRole r : kArmRoles)
    if (!layout_.find(r, arm)) layout_.add(role_base(r) + arm_suffix(arm), r, arm, role_size(r));
}

void Lowerer::declare_time() {
  if (!layout_.find(SymbolRole::Time, "")) layout_.add("t", SymbolRole::Time, "", 1);
}

void Lowerer::declare_object(const std::string& o) {
  if (!layout_.find(SymbolRole::ObjectPosition, o))
    layout_.add(o + ".position", SymbolRole::ObjectPosition, o, 3);
  if (!layout_.find(SymbolRole::ObjectSize, o))
    layout_.add(o + ".size", SymbolRole::ObjectSize, o, 1);
  if (!layout_.find(SymbolRole::ObjectYaw, o)) layout_.add(o + ".psi", SymbolRole::ObjectYaw, o, 1);
}

Value Lowerer::symbol(SymbolRole role, const std::string& owner, const std::string& name,
                      std::uint32_t size) {
  const Symbol* s = layout_.find(role, owner);
  if (!s) {
    if (role == SymbolRole::Time)
      declare_time();
    else if (role == SymbolRole::ObjectPosition || role == SymbolRole::ObjectSize ||
             role == SymbolRole::ObjectYaw)
      declare_object(owner);
    else
      declare_arm(owner);
    s = layout_.find(role, owner);
  }
  (void)name;
  (void)size;
  Value v;
  v.scalar = s->size == 1;
  for (std::uint32_t i = 0; i < s->size; ++i) v.e.push_back(g_.input(s->offset + i));
  if (role == SymbolRole::ObjectPosition || role == SymbolRole::ObjectSize ||
      role == SymbolRole::ObjectYaw)
    objects_used_.insert(owner);
  else if (role != SymbolRole::Time)
    arms_used_.insert(owner);
  return v;
}

bool Lowerer::is_arm_name(const std::string& name, std::string& base, std::string& arm) const {
  static const char* bases[] = {"x0", "dx", "psi", "x"};
  for (const char* b : bases) {
    const std::string bs(b);
    if (name == bs) {
      base = bs;
      arm = "";
      return true;
    }
    if (name.size() > bs.size() + 1 && name.compare(0, bs.size() + 1, bs + "_") == 0) {
      const std::string suffix = name.substr(bs.size() + 1);
      if (suffix == "left" || suffix == "right") {
        base = bs;
        arm = suffix;
        return true;
      }
    }
  }
  return false;
}

std::vector<std::string> Lowerer::value_names() const {
  std::vector<std::string> names = {"t", "np", "ca"};
  std::vector<std::string> arms = env_.arms;
  if (env_.infer_objects) arms = {"", "left", "right"};
  for (const auto& a : arms)
    for (SymbolRole r : kArmRoles) names.push_back(role_base(r) + arm_suffix(a));
  for (const auto& o : env_.objects) names.push_back(o);
  return names;
}

Value Lowerer::lower(const Ast& ast) { return value(ast); }

void Lowerer::check(const Value& v, int col) {
  if (v.size() > limits_.max_vector_size)
    throw SemanticError{col,
                        "vector of size " + std::to_string(v.size()) + " exceeds the limit of " +
                            std::to_string(limits_.max_vector_size),
                        ""};
  for (NodeId id : v.e) {
    if (g_.is_constant(id) && !std::isfinite(g_[id].value))
      throw SemanticError{col, "this evaluates to a non-finite constant",
                          "check for a division by zero, log of 0 or sqrt of a negative number"};
  }
}

Value Lowerer::value(const Ast& n) {
  switch (n.kind) {
    case Ast::Kind::Number: {
      Value v;
      v.e.push_back(g_.constant(n.number));
      return v;
    }
    case Ast::Kind::Name:
    case Ast::Kind::Attribute: {
      auto path = path_of(n);
      if (!path)
        throw SemanticError{n.col, "attribute `." + n.name + "` of a computed value",
                            "attributes are read from objects only, e.g. blue_cube.position"};
      const Ast* head = &n;
      while (head->kind == Ast::Kind::Attribute) head = head->kids[0].get();
      return name_value(*path, head->col, n.col);
    }
    case Ast::Kind::Call:
      return call(n);
    case Ast::Kind::Index:
      return index(n);
    case Ast::Kind::List:
      return list(n);
    case Ast::Kind::Unary: {
      Value v = value(*n.kids[0]);
      if (n.op == Tok::Minus)
        for (auto& e : v.e) e = g_.neg(e);
      check(v, n.col);
      return v;
    }
    case Ast::Kind::Binary:
      return binary(n);
    case Ast::Kind::Compare:
      return compare(n);
    case Ast::Kind::Slice:
      throw SemanticError{n.col, "a slice outside of brackets", "slices go inside v[...]"};
    case Ast::Kind::Keyword:
      throw SemanticError{n.col, "keyword argument `" + n.name + "=` outside of a call", ""};
  }
  throw SemanticError{n.col, "unsupported expression", ""};
}

Value Lowerer::name_value(const std::vector<std::string>& path, int head_col, int col) {
  const std::string full = join_path(path);
  const std::string& head = path[0];
  auto is_object = [&](const std::string& name) {
    return std::find(env_.objects.begin(), env_.objects.end(), name) != env_.objects.end();
  };
  std::string base, arm;
  const bool arm_name = is_arm_name(head, base, arm);
  const bool arm_exists =
      arm_name &&
      (env_.infer_objects || std::find(env_.arms.begin(), env_.arms.end(), arm) != env_.arms.end());

  if (path.size() == 1) {
    if (head == "t") return symbol(SymbolRole::Time, "", "t", 1);
    if (arm_exists) {
      for (SymbolRole r : kArmRoles)
        if (base == role_base(r)) return symbol(r, arm, head, role_size(r));
    }
    if (arm_name) {
      std::string arms;
      for (const auto& a : env_.arms) arms += (arms.empty() ? "" : ", ") + ("\"" + a + "\"");
      std::string hint = "this scene's arms: " + arms;
      if (env_.arms.size() == 1 && env_.arms[0].empty())
        hint = "this is a single-arm scene: use `" + base + "`";
      else if (arm.empty())
        hint = "this is a two-arm scene: use `" + base + "_left` or `" + base + "_right`";
      throw SemanticError{col, "unknown name `" + head + "`", hint};
    }
    if (is_object(head))
      throw SemanticError{head_col, "`" + head + "` is an object, not a value",
                          "use " + head + ".position, " + head + ".size or " + head + ".psi"};
    if (head == "np" || head == "ca")
      throw SemanticError{col, "`" + head + "` is a module, not a value",
                          "e.g. " + head + ".pi or " + head + ".norm_2(v)"};
    if (functions().count(head))
      throw SemanticError{col, "`" + head + "` is a function", "call it as ca." + head + "(...)"};
    if (head == "pi") throw SemanticError{col, "unknown name `pi`", "did you mean `np.pi`?"};
    const std::string near = closest_match(head, value_names());
    std::string hint = near.empty() ? "" : "did you mean `" + near + "`?";
    if (near.empty() && !env_.infer_objects) {
      std::string objs;
      for (const auto& o : env_.objects) objs += (objs.empty() ? "" : ", ") + o;
      hint = objs.empty() ? "the scene has no objects" : "objects in the scene: " + objs;
    }
    throw SemanticError{col, "unknown name `" + head + "`", hint};
  }

  if (head == "np" || head == "ca") {
    if (path.size() == 2 && path[1] == "pi") {
      Value v;
      v.e.push_back(g_.constant(std::numbers::pi));
      return v;
    }
    if ((path.size() == 2 && functions().count(path[1])) || full == "np.linalg.norm")
      throw SemanticError{col, "`" + full + "` is a function", "call it: " + full + "(...)"};
    std::vector<std::string> names = function_spellings();
    names.push_back("np.pi");
    names.push_back("ca.pi");
    const std::string near = closest_match(full, names);
    throw SemanticError{col, "unknown name `" + full + "`",
                        near.empty() ? "" : "did you mean `" + near + "`?"};
  }
  if (arm_exists || head == "t")
    throw SemanticError{col, "`" + head + "` has no attribute `" + path[1] + "`",
                        base == "x" ? "`" + head + "` is already the gripper position (3-vector)"
                                    : "robot variables are plain values"};
  if (is_object(head) || (env_.infer_objects && !arm_name)) {
    if (path.size() > 2)
      throw SemanticError{col, "`" + full + "`: objects have no nested attributes",
                          "use " + head + ".position, .size or .psi"};
    const std::string& attr = path[1];
    if (attr == "position" || attr == "x") return symbol(SymbolRole::ObjectPosition, head, full, 3);
    if (attr == "size") return symbol(SymbolRole::ObjectSize, head, full, 1);
    if (attr == "psi") return symbol(SymbolRole::ObjectYaw, head, full, 1);
    const std::string near = closest_match(attr, {"position", "size", "psi"});
    throw SemanticError{col, "unknown attribute `" + attr + "` of object `" + head + "`",
                        (near.empty() ? std::string() : "did you mean `" + near + "`? ") +
                            "(objects have position, size, psi; .x is an alias of .position)"};
  }
  const std::string near = closest_match(head, value_names());
  std::string hint = near.empty() ? "" : "did you mean `" + near + "`?";
  if (near.empty()) {
    std::string objs;
    for (const auto& o : env_.objects) objs += (objs.empty() ? "" : ", ") + o;
    hint = objs.empty() ? "the scene has no objects" : "objects in the scene: " + objs;
  }
  throw SemanticError{head_col, "unknown object `" + head + "`", hint};
}

Value Lowerer::elementwise(const Value& a, const Value& b, int col, const char* verb, Op op) {
  Value out;
  out.scalar = a.scalar && b.scalar;
  const std::size_t n = std::max(a.size(), b.size());
  if (a.size() != b.size() && a.size() != 1 && b.size() != 1)
    throw SemanticError{col,
                        std::string("cannot ") + verb + " vectors of size " +
                            std::to_string(a.size()) + " and " + std::to_string(b.size()),
                        "sizes must match, or one side must be a scalar"};
  for (std::size_t i = 0; i < n; ++i) {
    const NodeId x = a.e[a.size() == 1 ? 0 : i];
    const NodeId y = b.e[b.size() == 1 ? 0 : i];
    out.e.push_back(op == Op::Pow ? g_.pow(x, y) : g_.binary(op, x, y));
  }
  check(out, col);
  return out;
}

Value Lowerer::binary(const Ast& n) {
  const Value a = value(*n.kids[0]);
  const Value b = value(*n.kids[1]);
  switch (n.op) {
    case Tok::Plus:
      return elementwise(a, b, n.col, "add", Op::Add);
    case Tok::Minus:
      return elementwise(a, b, n.col, "subtract", Op::Sub);
    case Tok::Star:
      return elementwise(a, b, n.col, "multiply", Op::Mul);
    case Tok::Slash:
      return elementwise(a, b, n.col, "divide", Op::Div);
    case Tok::StarStar:
      return elementwise(a, b, n.col, "raise", Op::Pow);
    default:
      break;
  }
  throw SemanticError{n.col, "unsupported operator", ""};
}

Value Lowerer::compare(const Ast& n) {
  const Value a = value(*n.kids[0]);
  const Value b = value(*n.kids[1]);
  Op op = Op::Lt;
  switch (n.op) {
    case Tok::Lt:
      op = Op::Lt;
      break;
    case Tok::Le:
      op = Op::Le;
      break;
    case Tok::Gt:
      op = Op::Gt;
      break;
    case Tok::Ge:
      op = Op::Ge;
      break;
    case Tok::EqEq:
      op = Op::Eq;
      break;
    default:
      op = Op::Ne;
      break;
  }
  return elementwise(a, b, n.col, "compare", op);
}

long Lowerer::constant_integer(const Ast& ast, const char* what) {
  const Value v = value(ast);
  if (v.size() != 1 || !g_.is_constant(v.e[0]))
    throw SemanticError{ast.col, std::string(what) + " must be a constant integer",
                        "indices are fixed numbers such as 0, -1 or 1:3"};
  const double d = g_[v.e[0]].value;
  if (std::floor(d) != d || std::fabs(d) > 1e6)
    throw SemanticError{ast.col,
                        std::string(what) + " must be an integer, found " + std::to_string(d), ""};
  return static_cast<long>(d);
}

Value Lowerer::index(const Ast& n) {
  const Value base = value(*n.kids[0]);
  const Ast& sub = *n.kids[1];
  if (base.scalar)
    throw SemanticError{n.col, "cannot index a scalar",
                        "only vectors (x, positions, lists) take [i]"};
  const long size = static_cast<long>(base.size());
  auto range_hint = [&]() {
    std::string h =
        "valid indices are " + std::to_string(-size) + " .. " + std::to_string(size - 1);
    if (auto p = path_of(*n.kids[0])) {
      std::string b, a;
      if (p->size() == 1 && is_arm_name((*p)[0], b, a) && b == "x")
        h += "; `" + (*p)[0] + "` is the 3-D position, the yaw is `psi" + arm_suffix(a) + "`";
    }
    return h;
  };
  if (sub.kind != Ast::Kind::Slice) {
    long i = constant_integer(sub, "an index");
    const long orig = i;
    if (i < 0) i += size;
    if (i < 0 || i >= size)
      throw SemanticError{sub.col,
                          "index " + std::to_string(orig) +
                              " is out of range for a vector of size " + std::to_string(size),
                          range_hint()};
    Value v;
    v.e.push_back(base.e[static_cast<std::size_t>(i)]);
    return v;
  }
  long step = sub.kids[2] ? constant_integer(*sub.kids[2], "a slice step") : 1;
  if (step == 0) throw SemanticError{sub.kids[2]->col, "slice step cannot be zero", ""};
  auto bound = [&](const std::unique_ptr<Ast>& e, long dflt, long lo, long hi) {
    if (!e) return dflt;
    long v = constant_integer(*e, "a slice bound");
    if (v < 0) v += size;
    return std::clamp(v, lo, hi);
  };
  long start, stop;
  if (step > 0) {
    start = bound(sub.kids[0], 0, 0, size);
    stop = bound(sub.kids[1], size, 0, size);
  } else {
    start = bound(sub.kids[0], size - 1, -1, size - 1);
    stop = bound(sub.kids[1], -1, -1, size - 1);
  }
  Value v;
  v.scalar = false;
  for (long i = start; step > 0 ? i < stop : i > stop; i += step)
    v.e.push_back(base.e[static_cast<std::size_t>(i)]);
  if (v.e.empty())
    throw SemanticError{sub.col,
                        "the slice selects no elements of a vector of size " + std::to_string(size),
                        range_hint()};
  return v;
}

Value Lowerer::list(const Ast& n) {
  if (n.kids.empty()) throw SemanticError{n.col, "empty list", "vectors need at least one element"};
  if (n.kids.size() > limits_.max_vector_size)
    throw SemanticError{n.col,
                        "list of " + std::to_string(n.kids.size()) +
                            " elements exceeds the limit of " +
                            std::to_string(limits_.max_vector_size),
                        ""};
  Value v;
  v.scalar = false;
  for (const auto& k : n.kids) {
    const Value e = value(*k);
    if (e.size() != 1)
      throw SemanticError{k->col, "a list element is a vector of size " + std::to_string(e.size()),
                          "nested lists (matrices) are not part of the dialect; join vectors with "
                          "ca.vertcat(a, b)"};
    v.e.push_back(e.e[0]);
  }
  return v;
}

void Lowerer::note_distance(const Value& arg) {
  for (NodeId id : arg.e)
    for (std::uint32_t input : g_.inputs_of(id))
      for (const Symbol& s : layout_.symbols())
        if (s.role == SymbolRole::Position && input >= s.offset && input < s.offset + s.size)
          collision_arms_.insert(s.owner);
}

Value Lowerer::call(const Ast& n) {
  const Ast& callee = *n.kids[0];
  const auto path = path_of(callee);
  if (!path) throw SemanticError{n.col, "only functions can be called", "e.g. ca.norm_2(v)"};
  const std::string full = join_path(*path);
  std::optional<Fn> fn;
  if (path->size() == 1 && (*path)[0] == "abs")
    fn = Fn::Abs;
  else if (path->size() == 2 && ((*path)[0] == "ca" || (*path)[0] == "np")) {
    auto it = functions().find((*path)[1]);
    if (it != functions().end()) fn = it->second;
  } else if (full == "np.linalg.norm") {
    fn = Fn::LinalgNorm;
  }
  if (!fn) {
    std::string hint;
    const std::string near = closest_match(full, function_spellings());
    if (!near.empty())
      hint = "did you mean `" + near + "`?";
    else if (path->size() == 1 && functions().count(full))
      hint = "call it as ca." + full + "(...)";
    else if (full == "max" || full == "min")
      hint = "use ca.f" + full + "(a, b)";
    throw SemanticError{callee.col, "unknown function `" + full + "`", hint};
  }

  std::vector<const Ast*> args;
  const Ast* ord = nullptr;
  for (std::size_t i = 1; i < n.kids.size(); ++i) {
    const Ast* a = n.kids[i].get();
    if (a->kind == Ast::Kind::Keyword) {
      if (*fn == Fn::LinalgNorm && a->name == "ord" && !ord) {
        ord = a->kids[0].get();
        continue;
      }
      throw SemanticError{a->col, "`" + full + "` takes no keyword argument `" + a->name + "`", ""};
    }
    args.push_back(a);
  }
  auto arity_error = [&](const char* expected) {
    return SemanticError{
        n.col, "`" + full + "` takes " + expected + ", found " + std::to_string(args.size()), ""};
  };
  auto need = [&](std::size_t k, const char* expected) {
    if (args.size() != k) throw arity_error(expected);
  };

  auto sum = [&](const std::vector<NodeId>& e) {
    NodeId acc = e[0];
    for (std::size_t i = 1; i < e.size(); ++i) acc = g_.add(acc, e[i]);
    return acc;
  };
  auto scalar_of = [&](NodeId id) {
    Value v;
    v.e.push_back(id);
    return v;
  };
  auto norm = [&](Fn kind, const Value& v) -> NodeId {
    note_distance(v);
    switch (kind) {
      case Fn::Norm1: {
        std::vector<NodeId> a;
        for (NodeId e : v.e) a.push_back(g_.unary(Op::Abs, e));
        return sum(a);
      }
      case Fn::NormInf: {
        NodeId m = g_.unary(Op::Abs, v.e[0]);
        for (std::size_t i = 1; i < v.size(); ++i)
          m = g_.binary(Op::Max, m, g_.unary(Op::Abs, v.e[i]));
        return m;
      }
      case Fn::SumSqr: {
        std::vector<NodeId> a;
        for (NodeId e : v.e) a.push_back(g_.mul(e, e));
        return sum(a);
      }
      default: {
        if (v.size() == 1) return g_.unary(Op::Abs, v.e[0]);
        std::vector<NodeId> a;
        for (NodeId e : v.e) a.push_back(g_.mul(e, e));
        return g_.unary(Op::Sqrt, sum(a));
      }
    }
  };

  Value out;
  switch (*fn) {
    case Fn::Norm2:
    case Fn::Norm1:
    case Fn::NormInf:
    case Fn::SumSqr:
      need(1, "1 argument");
      out = scalar_of(norm(*fn, value(*args[0])));
      break;
    case Fn::LinalgNorm: {
      if (args.size() == 2 && !ord) {
        ord = args[1];
        args.pop_back();
      }
      need(1, "1 argument (and an optional ord)");
      Fn kind = Fn::Norm2;
      if (ord) {
        auto p = path_of(*ord);
        if (p && p->size() == 2 && ((*p)[0] == "np" || (*p)[0] == "ca") && (*p)[1] == "inf") {
          kind = Fn::NormInf;
        } else {
          const long o = constant_integer(*ord, "the norm order");
          if (o == 1)
            kind = Fn::Norm1;
          else if (o == 2)
            kind = Fn::Norm2;
          else
            throw SemanticError{ord->col, "norm order " + std::to_string(o) + " is not supported",
                                "use 1, 2 or np.inf"};
        }
      }
      out = scalar_of(norm(kind, value(*args[0])));
      break;
    }
    case Fn::Sum1:
      need(1, "1 argument");
      out = scalar_of(sum(value(*args[0]).e));
      break;
    case Fn::Dot: {
      need(2, "2 arguments");
      const Value a = value(*args[0]), b = value(*args[1]);
      if (a.size() != b.size())
        throw SemanticError{n.col,
                            "cannot take the dot product of vectors of size " +
                                std::to_string(a.size()) + " and " + std::to_string(b.size()),
                            "both must have the same size"};
      std::vector<NodeId> p;
      for (std::size_t i = 0; i < a.size(); ++i) p.push_back(g_.mul(a.e[i], b.e[i]));
      out = scalar_of(sum(p));
      break;
    }
    case Fn::Cross: {
      need(2, "2 arguments");
      const Value a = value(*args[0]), b = value(*args[1]);
      if (a.size() != 3 || b.size() != 3 || a.scalar || b.scalar)
        throw SemanticError{n.col,
                            "cross product needs two 3-vectors, found sizes " +
                                std::to_string(a.size()) + " and " + std::to_string(b.size()),
                            ""};
      auto c = [&](int i, int j) { return g_.sub(g_.mul(a.e[i], b.e[j]), g_.mul(a.e[j], b.e[i])); };
      out.scalar = false;
      out.e = {c(1, 2), c(2, 0), c(0, 1)};
      break;
    }
    case Fn::Vertcat: {
      if (args.empty()) throw arity_error("at least 1 argument");
      out.scalar = false;
      for (const Ast* a : args) {
        const Value v = value(*a);
        out.e.insert(out.e.end(), v.e.begin(), v.e.end());
      }
      break;
    }
    case Fn::Array: {
      need(1, "1 argument (a list)");
      out = value(*args[0]);
      break;
    }
    case Fn::Sqrt:
    case Fn::Exp:
    case Fn::Log:
    case Fn::Sin:
    case Fn::Cos:
    case Fn::Tan:
    case Fn::Abs: {
      need(1, "1 argument");
      static const std::map<Fn, Op> ops = {
          {Fn::Sqrt, Op::Sqrt}, {Fn::Exp, Op::Exp}, {Fn::Log, Op::Log}, {Fn::Sin, Op::Sin},
          {Fn::Cos, Op::Cos},   {Fn::Tan, Op::Tan}, {Fn::Abs, Op::Abs}};
      out = value(*args[0]);
      for (auto& e : out.e) e = g_.unary(ops.at(*fn), e);
      break;
    }
    case Fn::Atan2:
    case Fn::Max:
    case Fn::Min: {
      need(2, "2 arguments");
      const Value a = value(*args[0]), b = value(*args[1]);
      const Op op = *fn == Fn::Atan2 ? Op::Atan2 : (*fn == Fn::Max ? Op::Max : Op::Min);
      out = elementwise(a, b, n.col, "combine", op);
      break;
    }
    case Fn::IfElse: {
      need(3, "3 arguments (condition, value if true, value if false)");
      const Value c = value(*args[0]), a = value(*args[1]), b = value(*args[2]);
      std::size_t size = std::max({c.size(), a.size(), b.size()});
      for (const Value* v : {&c, &a, &b})
        if (v->size() != size && v->size() != 1)
          throw SemanticError{n.col,
                              "if_else arguments have sizes " + std::to_string(c.size()) + ", " +
                                  std::to_string(a.size()) + " and " + std::to_string(b.size()),
                              "sizes must match, or be scalars"};
      out.scalar = c.scalar && a.scalar && b.scalar;
      for (std::size_t i = 0; i < size; ++i)
        out.e.push_back(g_.if_else(c.e[c.size() == 1 ? 0 : i], a.e[a.size() == 1 ? 0 : i],
                                   b.e[b.size() == 1 ? 0 : i]));
      break;
    }
  }
  check(out, n.col);
  return out;
}

}  // namespace narrate::dialect
