// The core of World: the Bullet world and its settings, lookups, collision shapes and stepping.
// The other parts of World::Impl: multibody_builder.cpp (URDF -> Featherstone multibody),
// objects.cpp (rigid bodies and fixtures), arm_control.cpp (torque / hold modes, gripper, limits,
// kinematics) and world_views.cpp (contacts, snapshots, scene state, visuals).

#include "narrate/sim/world.hpp"

#include <cmath>

#include "narrate/core/error.hpp"
#include "world_impl.hpp"

namespace narrate::sim {
namespace {

// Convex margins: small, because the objects are small (a 4 cm cube).
constexpr double kMargin = 0.001;

}  // namespace

using bullet::bt;

World::Impl::Impl(const WorldOptions& o)
    : options(o), dispatcher(&config), world(&dispatcher, &broadphase, &solver, &config) {
  world.setGravity(bt(o.gravity));
  btContactSolverInfo& info = world.getSolverInfo();
  info.m_numIterations = o.solver_iterations;
  info.m_timeStep = o.time_step;
  // Determinism: fixed order, no randomisation; warm starting keeps stacks and grasps steady.
  info.m_solverMode &= ~SOLVER_RANDMIZE_ORDER;
  info.m_solverMode |= SOLVER_USE_WARMSTARTING | SOLVER_USE_2_FRICTION_DIRECTIONS;
  // Stop iterating once the impulses have settled (most steps need a few iterations).
  info.m_leastSquaresResidualThreshold = 1e-12;
  world.setSynchronizeAllMotionStates(false);
}

World::Impl::~Impl() {
  // Constraints and bodies leave the world before they are destroyed.
  for (auto& r : robots) {
    for (auto& m : r.hold_motors) world.removeMultiBodyConstraint(m.get());
    for (auto& m : r.finger_motors) world.removeMultiBodyConstraint(m.get());
    if (r.finger_coupling) world.removeMultiBodyConstraint(r.finger_coupling.get());
    for (auto& l : r.limits) world.removeMultiBodyConstraint(l.get());
    for (auto& c : r.colliders) world.removeCollisionObject(c.get());
    world.removeMultiBody(r.mb.get());
  }
  for (auto& o : objects) {
    if (o.body) world.removeRigidBody(o.body.get());
    if (o.fixture) world.removeCollisionObject(o.fixture.get());
  }
}

// ==== lookup
// =======================================================================================

World::Impl::Robot& World::Impl::robot(const std::string& name) {
  for (auto& r : robots)
    if (r.name == name) return r;
  throw InputError("unknown robot '" + name + "'" + robot_list());
}

std::string World::Impl::robot_list() const {
  std::string s;
  for (const auto& r : robots) s += (s.empty() ? "" : ", ") + r.name;
  return " (robots: " + (s.empty() ? std::string("none") : s) + ")";
}

World::Impl::Object& World::Impl::object(const std::string& name) {
  for (auto& o : objects)
    if (o.spec.name == name) return o;
  std::string s;
  for (const auto& o : objects) s += (s.empty() ? "" : ", ") + o.spec.name;
  throw InputError("unknown object '" + name + "' (objects: " + (s.empty() ? "none" : s) + ")");
}

// ==== shapes
// =======================================================================================

btCollisionShape* World::Impl::make_shape(const Shape& s) {
  std::unique_ptr<btCollisionShape> shape;
  switch (s.kind) {
    case ShapeKind::Box:
      shape = std::make_unique<btBoxShape>(bt(Vec3(s.size / 2.0)));
      break;
    case ShapeKind::Cylinder:
      shape = std::make_unique<btCylinderShapeZ>(btVector3(s.radius, s.radius, s.length / 2.0));
      break;
    case ShapeKind::Sphere:
      shape = std::make_unique<btSphereShape>(s.radius);
      break;
    case ShapeKind::Mesh: {
      auto hull = std::make_unique<btConvexHullShape>();
      for (const Vec3& v : s.mesh->vertices)
        hull->addPoint(bt(Vec3(v.cwiseProduct(s.scale))), false);
      hull->recalcLocalAabb();
      hull->optimizeConvexHull();
      shape = std::move(hull);
      break;
    }
  }
  shape->setMargin(kMargin);
  shapes.push_back(std::move(shape));
  return shapes.back().get();
}

btCompoundShape* World::Impl::make_compound() {
  auto c = std::make_unique<btCompoundShape>();
  btCompoundShape* raw = c.get();
  shapes.push_back(std::move(c));
  return raw;
}

// ==== World: building and time
// =====================================================================

World::World(WorldOptions options) : impl_(std::make_unique<Impl>(options)) {
  if (!(options.time_step > 0.0) || !std::isfinite(options.time_step))
    throw InputError("time step must be > 0");
}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::add_robot(const std::string& name, const RobotSpec& spec, const Pose& base,
                      const std::vector<double>& q0) {
  impl_->add_robot(name, spec, base, q0);
}

void World::add_object(const ObjectSpec& spec) { impl_->add_object(spec); }

void World::step(int ticks) {
  Impl& w = *impl_;
  for (int t = 0; t < ticks; ++t) {
    for (auto& r : w.robots) w.apply_commands(r);
    w.world.stepSimulation(w.options.time_step, 0, w.options.time_step);
    ++w.tick;
    for (auto& r : w.robots) w.read_back(r);
  }
}

double World::time() const { return static_cast<double>(impl_->tick) * impl_->options.time_step; }
std::uint64_t World::ticks() const { return impl_->tick; }
double World::time_step() const { return impl_->options.time_step; }

}  // namespace narrate::sim
