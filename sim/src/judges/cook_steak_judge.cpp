// Cook Steak: the pan (carried by both arms) ends on the burner, then the steak ends inside it;
// the pan never tilts more than `pan_tilt_deg` nor flies unheld (dropped).

#include <algorithm>
#include <cmath>

#include "judges/judges.hpp"
#include "judges/support.hpp"
#include "narrate/core/error.hpp"
#include "narrate/sim/contact_monitor.hpp"

namespace narrate::sim::judging {
namespace {

Pose burner_of(const ObjectSpec& stove) {
  for (const auto& f : stove.frames)
    if (f.name == "burner") return stove.pose * f.pose;
  throw InputError("the stove '" + stove.name + "' has no frame 'burner'");
}

class CookSteakJudge : public TaskJudge {
 public:
  CookSteakJudge(const SceneSpec& scene, const Thresholds& th)
      : th_(th), geo_(scene.geometry), burner_(burner_of(required_object(scene, "stove"))) {}

  void observe(const Snapshot& s) override {
    const double dt = clock_.step(s.t);
    const BodyMotion* pn = s.object("pan");
    const BodyMotion* st = s.object("steak");
    if (!pn || !st) return;
    max_tilt_ = std::max(max_tilt_, pn->pose.tilt());
    watch_flight(s, dt);
    const bool pan_on = on_burner(pn->pose);
    if (pan_on && pan_on_burner_since_ < 0) pan_on_burner_since_ = s.t;
    if (!pan_on) pan_on_burner_since_ = -1.0;
    const bool steak_in = in_pan(pn->pose, st->pose.position) && !grasped(s, "steak");
    if (steak_in && steak_in_pan_since_ < 0) steak_in_pan_since_ = s.t;
    if (!steak_in) steak_in_pan_since_ = -1.0;
  }

  void verdict(const Snapshot&, Verdict& v) const override {
    const Measure tilt = limit("largest pan tilt (deg)", max_tilt_ / kDeg, kNone, th_.pan_tilt_deg);
    const Measure drop = limit("longest unheld flight of the pan (s)", longest_unheld_airborne_,
                               kNone, th_.drop_time);
    v.measures.push_back(tilt);
    v.measures.push_back(drop);
    if (!tilt.ok) v.reasons.push_back("the pan tilted " + num(tilt.value) + " deg");
    if (!drop.ok) v.reasons.push_back("the pan was dropped");
    if (pan_on_burner_since_ < 0) v.reasons.push_back("the pan is not on the burner");
    if (steak_in_pan_since_ < 0) v.reasons.push_back("the steak is not in the pan");
    if (pan_on_burner_since_ >= 0 && steak_in_pan_since_ >= 0 &&
        steak_in_pan_since_ < pan_on_burner_since_)
      v.reasons.push_back("the steak went into the pan before the pan reached the burner");
    v.measures.push_back(limit("pan on the burner since (s)", pan_on_burner_since_, 0.0, kNone));
    v.measures.push_back(limit("steak in the pan since (s)", steak_in_pan_since_, 0.0, kNone));
  }

  std::vector<std::string> targets() const override { return {"pan", "steak"}; }

 private:
  // Neither resting on a fixture nor held: the pan is falling.
  void watch_flight(const Snapshot& s, double dt) {
    const bool supported =
        touching(s, "pan", [](const ContactSide& o) { return o.kind == BodyKind::Fixture; });
    const bool held = grasped(s, "pan");
    if (!supported && !held) {
      unheld_airborne_ += dt;
      longest_unheld_airborne_ = std::max(longest_unheld_airborne_, unheld_airborne_);
    } else {
      unheld_airborne_ = 0.0;
    }
  }

  bool on_burner(const Pose& pan) const {
    return (pan.position - burner_.position).head<2>().norm() <= th_.burner_xy &&
           std::abs(pan.position.z() - burner_.position.z()) <= th_.support_gap &&
           pan.tilt() <= th_.burner_tilt_deg * kDeg;
  }

  // Within the pan's inner wall, between its base and its rim.
  bool in_pan(const Pose& pan, const Vec3& p) const {
    const Vec3 rel = pan.inverse().isometry() * p;
    return rel.head<2>().norm() <= geo_.pan_inner_radius && rel.z() > 0.0 &&
           rel.z() <= geo_.pan_wall_height;
  }

  Thresholds th_;
  SceneGeometry geo_;
  Pose burner_;
  StepClock clock_;
  double max_tilt_ = 0.0, unheld_airborne_ = 0.0, longest_unheld_airborne_ = 0.0;
  double pan_on_burner_since_ = -1.0, steak_in_pan_since_ = -1.0;
};

}  // namespace

std::unique_ptr<TaskJudge> make_cook_steak_judge(const SceneSpec& scene, const Thresholds& th) {
  required_object(scene, "pan");
  required_object(scene, "steak");
  return std::make_unique<CookSteakJudge>(scene, th);
}

}  // namespace narrate::sim::judging
