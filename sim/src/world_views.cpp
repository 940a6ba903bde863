// The views of a World: contacts with impulses, the snapshot the judges read, the scene state
// the planner and the MPC see, and the posed shapes the renderer draws.

#include <cmath>
#include <map>

#include "narrate/sim/bounds.hpp"
#include "world_impl.hpp"

namespace narrate::sim {
namespace {

// Contacts closer than this count as touching.
constexpr double kTouching = 1e-3;

}  // namespace

using bullet::eig;

ContactSide World::Impl::side(const btCollisionObject* obj, int child) const {
  ContactSide s;
  const int user = obj->getUserIndex();
  if (user < 0 || user >= static_cast<int>(collider_info.size())) return s;
  const bullet::ColliderInfo& info = collider_info[user];
  s.kind = info.kind;
  s.body = info.kind == BodyKind::Robot ? robots[info.body].name : objects[info.body].spec.name;
  const std::size_t c = child >= 0 && child < static_cast<int>(info.child_parts.size()) ? child : 0;
  if (!info.child_parts.empty()) {
    s.part = info.child_parts[c];
    s.finger = info.child_finger[c];
  }
  return s;
}

std::vector<Contact> World::contacts() const {
  const Impl& w = *impl_;
  std::vector<Contact> out;
  btCollisionDispatcher& d = const_cast<btCollisionDispatcher&>(w.dispatcher);
  const int n = d.getNumManifolds();
  for (int i = 0; i < n; ++i) {
    const btPersistentManifold* m = d.getManifoldByIndexInternal(i);
    // One contact per touching pair of parts; impulses summed, the deepest point reported.
    std::map<std::pair<int, int>, Contact> per_part;
    for (int k = 0; k < m->getNumContacts(); ++k) {
      const btManifoldPoint& pt = m->getContactPoint(k);
      if (pt.getDistance() > kTouching) continue;
      const auto key = std::make_pair(pt.m_index0, pt.m_index1);
      auto it = per_part.find(key);
      if (it == per_part.end()) {
        Contact c;
        c.a = w.side(m->getBody0(), pt.m_index0);
        c.b = w.side(m->getBody1(), pt.m_index1);
        c.distance = 1e9;
        it = per_part.emplace(key, std::move(c)).first;
      }
      Contact& c = it->second;
      c.normal_impulse += pt.getAppliedImpulse();
      if (pt.getDistance() < c.distance) {
        c.distance = pt.getDistance();
        c.position = eig(pt.getPositionWorldOnB());
        c.normal = eig(pt.m_normalWorldOnB);
      }
    }
    for (auto& [key, c] : per_part) out.push_back(std::move(c));
  }
  return out;
}

const BodyMotion* Snapshot::object(std::string_view name) const {
  for (const auto& o : objects)
    if (o.name == name) return &o;
  return nullptr;
}

Snapshot World::snapshot() const {
  Snapshot s;
  s.t = time();
  for (const auto& o : impl_->objects) s.objects.push_back(object_motion(o.spec.name));
  for (const auto& r : impl_->robots) {
    if (r.finger_links.empty()) continue;
    GripperSnapshot g;
    g.robot = r.name;
    g.tcp = tcp_pose(r.name);
    g.width = gripper(r.name).width;
    g.target_width = r.gripper.width;
    g.finger_links = r.finger_link_names;
    s.grippers.push_back(std::move(g));
  }
  s.contacts = contacts();
  return s;
}

namespace {

ObjectState object_state(const std::string& name, const Pose& p, double size,
                         const ObjectGeometry& geometry, const std::string& parent = {}) {
  ObjectState st;
  st.name = name;
  st.parent = parent;
  st.geometry = geometry;
  st.position = p.position;
  st.size = size;
  st.psi = p.yaw();
  st.orientation =
      Eigen::Vector4d(p.orientation.x(), p.orientation.y(), p.orientation.z(), p.orientation.w());
  return st;
}

}  // namespace

SceneState World::scene_state() const {
  SceneState s;
  s.t = time();
  const bool single = impl_->robots.size() == 1;
  for (const auto& r : impl_->robots) {
    ArmState a;
    a.name = single ? "" : r.name;
    const Iso3 tcp = impl_->link_world(r, r.tcp_link);
    a.position = tcp.translation();
    a.x0 = a.position;
    const Vec3 x = tcp.linear().col(0);
    a.psi = std::atan2(x.y(), x.x());
    const Eigen::MatrixXd J = impl_->jacobian(r, r.tcp_link);
    Eigen::VectorXd qd(static_cast<Eigen::Index>(r.arm_links.size()));
    for (std::size_t k = 0; k < r.arm_links.size(); ++k)
      qd[static_cast<Eigen::Index>(k)] = r.mb->getJointVel(r.arm_links[k]);
    a.velocity = (J * qd).head<3>();
    a.gripper_width = gripper(r.name).width;
    a.hand = hand_box(r.spec);
    s.arms.push_back(std::move(a));
  }
  for (const auto& o : impl_->objects) {
    const Pose p = Pose::from(impl_->object_world(o));
    s.objects.push_back(
        object_state(o.spec.name, p, o.spec.size > 0.0 ? o.spec.size : 0.01, o.spec.geometry));
    for (const auto& f : o.spec.frames)
      s.objects.push_back(
          object_state(o.spec.name + "_" + f.name, p * f.pose, f.size, f.geometry, o.spec.name));
  }
  return s;
}

std::vector<VisualShape> World::visuals() const {
  std::vector<VisualShape> out;
  for (const auto& r : impl_->robots) {
    const RobotDescription& d = r.spec.description;
    for (std::size_t l = 0; l < d.links.size(); ++l) {
      if (d.links[l].visuals.empty()) continue;
      const Pose link = Pose::from(impl_->link_world(r, static_cast<int>(l)));
      for (const auto& v : d.links[l].visuals)
        out.push_back({v.shape, link * v.origin, v.appearance});
    }
  }
  for (const auto& o : impl_->objects) {
    const Pose p = Pose::from(impl_->object_world(o));
    for (const auto& part : o.spec.parts)
      out.push_back({part.shape, p * part.pose, part.appearance});
  }
  return out;
}

}  // namespace narrate::sim
