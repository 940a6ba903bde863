#include "narrate/dialect/keep_out.hpp"

#include <array>
#include <cmath>
#include <optional>
#include <unordered_map>

#include "narrate/core/error.hpp"
#include "narrate/symbolic/tape.hpp"

namespace narrate::dialect {
namespace {

using symbolic::Graph;
using symbolic::kNoNode;
using symbolic::NodeId;
using symbolic::Op;

// The tape outputs of one sphere g = R - T(S) <= 0 with S quadratic in x: R, S(0), grad S(0)
// (3), and the Hessian of S: H00, H11, H22, H10, H20, H21.
constexpr std::uint32_t kOutputs = 11;
// Relative tolerance of the Hessian's checks: exact arithmetic gives 2 k I to the last bit.
constexpr double kTolerance = 1e-9;

// A recognised sphere; its tape outputs start at `first`.
struct Shape {
  std::string field;
  int element = 0;
  std::string arm;
  bool squared = false;  // R - S (a squared distance), else R - sqrt(S)
  std::uint32_t first = 0;
};

// Per node: whether it depends on a decision variable (children precede their parents).
std::vector<char> decision_dependent(const Graph& g, const InputLayout& layout) {
  std::vector<char> decision(layout.size(), 0);
  for (const Symbol& s : layout.symbols())
    for (std::uint32_t i = 0; i < s.size; ++i) decision[s.offset + i] = s.decision;
  std::vector<char> dep(g.size(), 0);
  for (NodeId i = 0; i < g.size(); ++i) {
    const symbolic::Node& n = g[i];
    if (n.op == Op::Input) {
      dep[i] = decision[static_cast<std::size_t>(n.value)];
      continue;
    }
    for (NodeId c : {n.a, n.b, n.c})
      if (c != kNoNode && dep[c]) dep[i] = 1;
  }
  return dep;
}

// True when `s` is a polynomial in the decision variables: each node that depends on them is
// an input, a sum, difference, product or negation, a whole power, or a quotient by a
// parameter. (Then a Hessian free of decision variables means s is quadratic.)
bool polynomial(const Graph& g, NodeId s, const std::vector<char>& dep) {
  const NodeId roots[] = {s};
  const std::vector<char> mark = g.reachable(roots);
  for (NodeId i = 0; i < mark.size(); ++i) {
    if (!mark[i] || !dep[i]) continue;
    const symbolic::Node& n = g[i];
    switch (n.op) {
      case Op::Input:
      case Op::Add:
      case Op::Sub:
      case Op::Mul:
      case Op::Neg:
        break;
      case Op::PowC:
        if (n.value < 0.0 || n.value != std::floor(n.value)) return false;
        break;
      case Op::Div:
        if (dep[n.b]) return false;
        break;
      default:
        return false;
    }
  }
  return true;
}

// The arm whose position holds every decision variable `s` depends on; nullptr when none does
// (another variable, two arms) or when `s` depends on none.
const Symbol* position_of(const Graph& g, NodeId s, const InputLayout& layout) {
  const Symbol* arm = nullptr;
  for (std::uint32_t input : g.inputs_of(s)) {
    const Symbol* owner = nullptr;
    for (const Symbol& sym : layout.symbols())
      if (input >= sym.offset && input < sym.offset + sym.size) owner = &sym;
    if (!owner || !owner->decision) continue;
    if (owner->role != SymbolRole::Position || (arm && arm != owner)) return nullptr;
    arm = owner;
  }
  return arm;
}

// Builds the spheres' tape outputs.
class Recogniser {
 public:
  explicit Recogniser(const Formulation& f) : g_(*f.graph), layout_(f.layout) {}

  // Adds the sphere of `root` when it is one.
  void add(NodeId root, const std::string& field, int element) {
    const symbolic::Node n = g_[root];
    if (n.op != Op::Sub || dep()[n.a] || !dep()[n.b]) return;
    Shape shape{field, element, "", g_[n.b].op != Op::Sqrt, 0};
    const NodeId s = shape.squared ? n.b : g_[n.b].a;
    if (!polynomial(g_, s, dep())) return;
    const Symbol* arm = position_of(g_, s, layout_);
    if (!arm) return;
    const std::array<NodeId, 3> x = {g_.input(arm->offset), g_.input(arm->offset + 1),
                                     g_.input(arm->offset + 2)};
    std::optional<std::array<NodeId, 6>> h = hessian(s, x);
    if (!h) return;
    std::unordered_map<std::uint32_t, NodeId> origin;
    for (std::uint32_t i = 0; i < 3; ++i) origin[arm->offset + i] = g_.constant(0.0);
    std::vector<NodeId> at_origin = g_.gradient(s, x);
    at_origin.insert(at_origin.begin(), s);
    at_origin = g_.substitute(at_origin, origin);
    shape.arm = arm->owner;
    shape.first = static_cast<std::uint32_t>(outputs_.size());
    outputs_.push_back(n.a);
    outputs_.insert(outputs_.end(), at_origin.begin(), at_origin.end());
    outputs_.insert(outputs_.end(), h->begin(), h->end());
    shapes_.push_back(std::move(shape));
  }
  std::vector<Shape>& shapes() { return shapes_; }
  std::shared_ptr<const symbolic::Tape> tape() const {
    return std::make_shared<symbolic::Tape>(g_, outputs_, layout_.size());
  }

 private:
  // Decision dependence of the graph's nodes before this recogniser added any.
  const std::vector<char>& dep() {
    if (dep_.empty()) dep_ = decision_dependent(g_, layout_);
    return dep_;
  }
  // The Hessian of s in x (H00, H11, H22, H10, H20, H21), when it is free of decision
  // variables and its diagonal is not structurally zero.
  std::optional<std::array<NodeId, 6>> hessian(NodeId s, const std::array<NodeId, 3>& x) {
    std::array<NodeId, 6> h;
    h.fill(g_.constant(0.0));
    int diagonal = 0;
    for (const symbolic::HessianEntry& e : g_.hessian_lower(s, x)) {
      for (std::uint32_t input : g_.inputs_of(e.node))
        if (decision_input(input)) return std::nullopt;
      const std::size_t slot = e.row == e.col ? e.row : e.row + e.col + 2;  // 10->3 20->4 21->5
      h[slot] = e.node;
      diagonal += e.row == e.col;
    }
    if (diagonal != 3) return std::nullopt;
    return h;
  }
  bool decision_input(std::uint32_t input) const {
    for (const Symbol& sym : layout_.symbols())
      if (input >= sym.offset && input < sym.offset + sym.size) return sym.decision;
    return false;
  }

  Graph g_;
  InputLayout layout_;
  std::vector<char> dep_;
  std::vector<NodeId> outputs_;
  std::vector<Shape> shapes_;
};

// The sphere of one shape's evaluated outputs `o`; nullopt when the Hessian is not a positive
// multiple of the identity there, or the inequality holds everywhere.
std::optional<KeepOutSphere> sphere_of(const Shape& shape, const double* o) {
  const double r = o[0], s0 = o[1], h = o[5];
  if (!(h > 0.0) || !std::isfinite(h)) return std::nullopt;
  for (int i = 6; i < 8; ++i)
    if (std::abs(o[i] - h) > kTolerance * h) return std::nullopt;
  for (int i = 8; i < 11; ++i)
    if (std::abs(o[i]) > kTolerance * h) return std::nullopt;
  // S(x) = k |x - p|^2 + c with k = h / 2, p = -grad S(0) / h, c = S(0) - k |p|^2.
  const double k = h / 2.0;
  const Vec3 p = -Vec3(o[2], o[3], o[4]) / h;
  const double c = s0 - k * p.squaredNorm();
  double squared = 0.0;
  if (shape.squared) {
    squared = (r - c) / k;
  } else {
    if (!(r > 0.0) || c < -kTolerance * (1.0 + std::abs(s0))) return std::nullopt;
    squared = (r * r - c) / k;
  }
  if (!(squared > 0.0) || !std::isfinite(squared) || !p.allFinite()) return std::nullopt;
  return KeepOutSphere{shape.field, shape.element, shape.arm, p, std::sqrt(squared)};
}

}  // namespace

struct KeepOutShapes::Impl {
  InputLayout layout;
  std::vector<Shape> shapes;
  symbolic::Evaluator evaluator;
};

KeepOutShapes::KeepOutShapes(const Formulation& f) : impl_(std::make_unique<Impl>()) {
  impl_->layout = f.layout;
  if (!f.graph) return;
  Recogniser r(f);
  for (const Constraint& c : f.inequalities) {
    if (c.collision_arms.empty()) continue;  // no distance to the gripper in it
    for (std::size_t e = 0; e < c.elements.size(); ++e)
      r.add(c.elements[e], c.field, static_cast<int>(e));
  }
  impl_->shapes = std::move(r.shapes());
  if (!impl_->shapes.empty()) impl_->evaluator = symbolic::Evaluator(r.tape(), 1);
}

KeepOutShapes::~KeepOutShapes() = default;
KeepOutShapes::KeepOutShapes(KeepOutShapes&&) noexcept = default;
KeepOutShapes& KeepOutShapes::operator=(KeepOutShapes&&) noexcept = default;

std::size_t KeepOutShapes::size() const { return impl_->shapes.size(); }

std::vector<KeepOutSphere> KeepOutShapes::at(const SceneState& scene) {
  std::vector<KeepOutSphere> out;
  if (impl_->shapes.empty()) return out;
  std::vector<double> in(impl_->layout.size(), 0.0);
  try {
    impl_->layout.fill(scene, in);
  } catch (const InputError&) {
    return out;  // a name the formulation uses is not in this scene
  }
  symbolic::Evaluator& ev = impl_->evaluator;
  for (std::uint32_t i = 0; i < in.size(); ++i) ev.input(i)[0] = in[i];
  ev.run();
  double o[kOutputs];
  for (const Shape& shape : impl_->shapes) {
    for (std::uint32_t k = 0; k < kOutputs; ++k) o[k] = ev.output(shape.first + k)[0];
    if (auto s = sphere_of(shape, o)) out.push_back(std::move(*s));
  }
  return out;
}

}  // namespace narrate::dialect
