// The contact-and-knock monitor: robot contact events (continuous contact of one link with one
// body, impulses summed), grasps (two fingers of one gripper on an object) and knocked
// non-targets; at the end, the Co flag and what collided.

#include "narrate/sim/contact_monitor.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "judges/support.hpp"

namespace narrate::sim {

using judging::cm;
using judging::kNone;
using judging::limit;
using judging::num;

bool grasped(const Snapshot& s, std::string_view object) {
  for (const auto& g : s.grippers) {
    std::set<std::string> fingers;
    for (const auto& c : s.contacts) {
      if (c.a.body == g.robot && c.a.finger && c.b.body == object) fingers.insert(c.a.part);
      if (c.b.body == g.robot && c.b.finger && c.a.body == object) fingers.insert(c.b.part);
    }
    if (fingers.size() >= 2) return true;
  }
  return false;
}

ContactMonitor::ContactMonitor(std::vector<std::string> targets, const Thresholds& thresholds)
    : targets_(std::move(targets)), th_(thresholds) {}

void ContactMonitor::observe(const Snapshot& s) {
  if (!started_) {
    initial_ = s.objects;
    started_ = true;
  }
  observe_knocks(s);
  observe_events(s);
  observe_grasps(s);
}

// Knocked non-targets: the farthest any of them moved from its initial place.
void ContactMonitor::observe_knocks(const Snapshot& s) {
  for (const auto& o : s.objects) {
    if (o.fixed || std::find(targets_.begin(), targets_.end(), o.name) != targets_.end()) continue;
    const auto o0 = std::find_if(initial_.begin(), initial_.end(),
                                 [&](const BodyMotion& m) { return m.name == o.name; });
    if (o0 == initial_.end()) continue;
    const double d = (o.pose.position - o0->pose.position).norm();
    if (d > max_knock_) {
      max_knock_ = d;
      max_knock_object_ = o.name;
    }
  }
}

// Robot contact events: continuous contact of one robot link with one body.
void ContactMonitor::observe_events(const Snapshot& s) {
  std::vector<ContactEvent> now;
  for (const auto& c : s.contacts) {
    for (int side = 0; side < 2; ++side) {
      const ContactSide& r = side == 0 ? c.a : c.b;
      const ContactSide& o = side == 0 ? c.b : c.a;
      if (r.kind != BodyKind::Robot || (o.kind == BodyKind::Robot && o.body == r.body)) continue;
      if (side == 1 && o.kind == BodyKind::Robot) continue;  // robot-robot: once
      ContactEvent e{r.body, r.part, o.body, o.kind, r.finger, s.t, s.t, c.normal_impulse};
      bool merged = false;
      for (auto& x : now)
        if (x.robot == e.robot && x.link == e.link && x.other == e.other) {
          x.impulse += e.impulse;
          merged = true;
        }
      if (!merged) now.push_back(e);
    }
  }
  std::vector<ContactEvent> still_open;
  for (auto& e : now) {
    auto it = std::find_if(open_events_.begin(), open_events_.end(), [&](const ContactEvent& x) {
      return x.robot == e.robot && x.link == e.link && x.other == e.other;
    });
    if (it != open_events_.end()) {
      it->end = s.t;
      it->impulse += e.impulse;
      still_open.push_back(*it);
    } else {
      still_open.push_back(e);
    }
  }
  for (const auto& e : open_events_) {
    const bool continued = std::any_of(still_open.begin(), still_open.end(), [&](const auto& x) {
      return x.robot == e.robot && x.link == e.link && x.other == e.other;
    });
    // Only events strong enough to matter are kept.
    if (!continued && e.impulse >= th_.collision_impulse) events_.push_back(e);
  }
  open_events_ = std::move(still_open);
}

// Grasps: an object touched by two fingers of one gripper.
void ContactMonitor::observe_grasps(const Snapshot& s) {
  std::vector<Grasp> grasps_now;
  for (const auto& g : s.grippers) {
    std::map<std::string, std::set<std::string>> touched;
    for (const auto& c : s.contacts) {
      if (c.a.body == g.robot && c.a.finger && c.b.kind == BodyKind::Object)
        touched[c.b.body].insert(c.a.part);
      if (c.b.body == g.robot && c.b.finger && c.a.kind == BodyKind::Object)
        touched[c.a.body].insert(c.b.part);
    }
    for (const auto& [object, fingers] : touched)
      if (fingers.size() >= 2) grasps_now.push_back({g.robot, object, s.t, s.t});
  }
  std::vector<Grasp> open;
  for (auto& g : grasps_now) {
    auto it = std::find_if(open_grasps_.begin(), open_grasps_.end(), [&](const Grasp& x) {
      return x.robot == g.robot && x.object == g.object;
    });
    if (it != open_grasps_.end()) {
      it->end = s.t;
      open.push_back(*it);
    } else {
      open.push_back(g);
    }
  }
  for (const auto& g : open_grasps_) {
    const bool continued = std::any_of(open.begin(), open.end(), [&](const Grasp& x) {
      return x.robot == g.robot && x.object == g.object;
    });
    if (!continued) grasps_.push_back(g);
  }
  open_grasps_ = std::move(open);
}

// A finger contact with an object within `grasp_window` of a grasp of it belongs to the grasp.
bool ContactMonitor::excused(const ContactEvent& e, const std::vector<Grasp>& grasps) const {
  // Fingertips brushing the table while picking are normal; pressing on it is not.
  if (e.other_kind == BodyKind::Fixture && e.finger && e.impulse < th_.finger_fixture_impulse)
    return true;
  if (e.other_kind != BodyKind::Object) return false;
  return std::any_of(grasps.begin(), grasps.end(), [&](const Grasp& g) {
    return g.robot == e.robot && g.object == e.other && e.end >= g.start - th_.grasp_window &&
           e.start <= g.end + th_.grasp_window;
  });
}

void ContactMonitor::verdict(Verdict& v) const {
  // Co: knocked non-targets and unexcused robot contacts.
  const Measure knock = limit("most displaced non-target (m)", max_knock_, kNone, th_.knocked);
  v.measures.push_back(knock);
  if (!knock.ok) {
    v.collision = true;
    v.collisions.push_back(max_knock_object_ + " was knocked " + cm(max_knock_));
  }
  std::vector<ContactEvent> all = events_;
  for (const auto& e : open_events_)
    if (e.impulse >= th_.collision_impulse) all.push_back(e);
  std::vector<Grasp> grasps = grasps_;
  grasps.insert(grasps.end(), open_grasps_.begin(), open_grasps_.end());
  int counted = 0;
  for (const auto& e : all) {
    if (excused(e, grasps)) continue;
    ++counted;
    if (v.collisions.size() < 8)
      v.collisions.push_back(e.robot + "/" + e.link + " hit " + e.other +
                             " at t = " + num(e.start) + " s (" + num(e.impulse) + " N s)");
  }
  v.measures.push_back(limit("collision events", counted, kNone, 0.0));
  if (counted > 0) v.collision = true;
}

}  // namespace narrate::sim
