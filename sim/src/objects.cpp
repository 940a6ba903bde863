// The objects: rigid bodies (movable, mass spread over the colliding parts by volume, body frame
// at the centre of mass on the principal axes) and fixtures (static collision objects) built
// from ObjectSpec, and what World says about them.

#include <cmath>

#include "narrate/core/error.hpp"
#include "world_impl.hpp"

namespace narrate::sim {
namespace {

using bullet::bt;

void check_object(const ObjectSpec& spec) {
  if (spec.name.empty()) throw InputError("an object needs a name");
  if (!std::isfinite(spec.mass)) throw InputError("object '" + spec.name + "': mass is not finite");
  if (!spec.pose.position.allFinite() || !spec.pose.orientation.coeffs().allFinite())
    throw InputError("object '" + spec.name + "': pose is not finite");
}

// Mass spread over the colliding parts by volume, in the object frame.
bullet::MassProps mass_props(const ObjectSpec& spec) {
  bullet::MassProps props;
  double volume = 0.0;
  for (const auto& p : spec.parts)
    if (p.collides) volume += p.shape.volume();
  if (!spec.fixed() && volume <= 0.0)
    throw InputError("object '" + spec.name + "': a movable object needs colliding parts");
  if (spec.fixed()) return props;
  for (const auto& p : spec.parts) {
    if (!p.collides) continue;
    const double m = spec.mass * p.shape.volume() / volume;
    const Eigen::Matrix3d R = p.pose.orientation.toRotationMatrix();
    const Vec3 c = p.pose.isometry() * p.shape.centroid();
    props.add(m, c, m * R * p.shape.unit_inertia() * R.transpose());
  }
  return props;
}

std::unique_ptr<btCollisionObject> make_fixture(btCompoundShape* compound, const Iso3& pose,
                                                const SurfaceMaterial& mat, int user) {
  auto obj = std::make_unique<btCollisionObject>();
  obj->setCollisionShape(compound);
  obj->setWorldTransform(bt(pose));
  obj->setFriction(mat.friction);
  obj->setRollingFriction(mat.rolling_friction);
  obj->setSpinningFriction(mat.spinning_friction);
  obj->setRestitution(mat.restitution);
  obj->setUserIndex(user);
  obj->setCollisionFlags(obj->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
  return obj;
}

std::unique_ptr<btRigidBody> make_body(btCompoundShape* compound, const Iso3& body_pose,
                                       double mass, const Vec3& moments, const SurfaceMaterial& mat,
                                       int user) {
  btRigidBody::btRigidBodyConstructionInfo ci(mass, nullptr, compound, bt(moments));
  ci.m_startWorldTransform = bt(body_pose);
  ci.m_friction = mat.friction;
  ci.m_rollingFriction = mat.rolling_friction;
  ci.m_spinningFriction = mat.spinning_friction;
  ci.m_restitution = mat.restitution;
  ci.m_linearDamping = 0.0;
  ci.m_angularDamping = 0.0;
  auto body = std::make_unique<btRigidBody>(ci);
  body->setUserIndex(user);
  body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_HAS_FRICTION_ANCHOR);
  // Resting objects sleep (cheap) and wake when touched; thresholds suit small objects.
  body->setSleepingThresholds(0.005, 0.02);
  return body;
}

}  // namespace

void World::Impl::add_object(const ObjectSpec& spec) {
  for (const auto& o : objects)
    if (o.spec.name == spec.name)
      throw InputError("object '" + spec.name + "' is already in the world");
  for (const auto& r : robots)
    if (r.name == spec.name) throw InputError("object '" + spec.name + "' has a robot's name");
  check_object(spec);
  Object o;
  o.spec = spec;
  o.spec.pose.orientation.normalize();

  const bullet::MassProps props = mass_props(spec);
  Iso3 body_in_object = Iso3::Identity();
  Vec3 moments = Vec3::Zero();
  if (!spec.fixed()) {
    const auto [R, m] = props.principal();
    body_in_object.linear() = R;
    body_in_object.translation() = props.com;
    moments = m;
  }
  o.object_in_body = body_in_object.inverse();

  btCompoundShape* compound = make_compound();
  bullet::ColliderInfo info;
  info.kind = spec.fixed() ? BodyKind::Fixture : BodyKind::Object;
  info.body = static_cast<int>(objects.size());
  for (const auto& p : spec.parts) {
    if (!p.collides) continue;
    compound->addChildShape(bt(o.object_in_body * p.pose.isometry()), make_shape(p.shape));
    info.child_parts.push_back(p.name);
    info.child_finger.push_back(false);
  }
  const Iso3 world_pose = o.spec.pose.isometry();
  const int user = static_cast<int>(collider_info.size());
  collider_info.push_back(std::move(info));
  if (spec.fixed()) {
    o.fixed_pose = world_pose;
    o.fixture = make_fixture(compound, world_pose, spec.material, user);
    world.addCollisionObject(o.fixture.get(), btBroadphaseProxy::StaticFilter,
                             btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
  } else {
    o.body =
        make_body(compound, world_pose * body_in_object, spec.mass, moments, spec.material, user);
    world.addRigidBody(o.body.get());
  }
  objects.push_back(std::move(o));
}

// ==== World: objects
// ===============================================================================

std::vector<std::string> World::object_names() const {
  std::vector<std::string> out;
  for (const auto& o : impl_->objects) out.push_back(o.spec.name);
  return out;
}

const ObjectSpec& World::object_spec(const std::string& object) const {
  return impl_->object(object).spec;
}

BodyMotion World::object_motion(const std::string& object) const {
  const auto& o = impl_->object(object);
  BodyMotion m;
  m.name = o.spec.name;
  m.fixed = o.spec.fixed();
  const Iso3 pose = impl_->object_world(o);
  m.pose = Pose::from(pose);
  if (o.body) {
    const Vec3 w = bullet::eig(o.body->getAngularVelocity());
    const Vec3 com = bullet::eig(o.body->getWorldTransform().getOrigin());
    m.angular_velocity = w;
    m.linear_velocity =
        bullet::eig(o.body->getLinearVelocity()) + w.cross(pose.translation() - com);
  }
  return m;
}

Pose World::object_pose(const std::string& object) const {
  return Pose::from(impl_->object_world(impl_->object(object)));
}

Pose World::object_frame(const std::string& object, const std::string& frame) const {
  const auto& o = impl_->object(object);
  for (const auto& f : o.spec.frames)
    if (f.name == frame) return Pose::from(impl_->object_world(o)) * f.pose;
  throw InputError("object '" + object + "' has no frame '" + frame + "'");
}

void World::set_object_pose(const std::string& object, const Pose& pose) {
  auto& o = impl_->object(object);
  if (!o.body) throw InputError("object '" + object + "' is a fixture and cannot move");
  if (!pose.position.allFinite() || !pose.orientation.coeffs().allFinite())
    throw InputError("object '" + object + "': pose is not finite");
  Pose p = pose;
  p.orientation.normalize();
  const btTransform t = bt(p.isometry() * o.object_in_body.inverse());
  o.body->setWorldTransform(t);
  o.body->setInterpolationWorldTransform(t);
  o.body->setLinearVelocity(btVector3(0, 0, 0));
  o.body->setAngularVelocity(btVector3(0, 0, 0));
  o.body->setInterpolationLinearVelocity(btVector3(0, 0, 0));
  o.body->setInterpolationAngularVelocity(btVector3(0, 0, 0));
  o.body->clearForces();
  o.body->activate(true);
}

}  // namespace narrate::sim
