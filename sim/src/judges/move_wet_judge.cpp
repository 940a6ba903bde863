// Move Wet (DESIGN §4): the sponge ends in the sink, and it drips for at most `drip_time` on the
// way. Drip time counts only while the sponge touches no fixture (off the table), its centre is
// more than `drip_rest_radius` (horizontally) from where it rested, and it is over neither the
// pan's opening nor the sink (the column above the basin counts as the sink). Lifting straight up
// from its place is exempt: the table there is wet already.

#include <cmath>
#include <optional>

#include "judges/judges.hpp"
#include "judges/support.hpp"

namespace narrate::sim::judging {
namespace {

class MoveWetJudge : public TaskJudge {
 public:
  MoveWetJudge(const SceneSpec& scene, const Thresholds& th)
      : th_(th),
        geo_(scene.geometry),
        sink_inverse_(required_object(scene, "sink").pose.inverse().isometry()) {}

  void observe(const Snapshot& s) override {
    const double dt = clock_.step(s.t);
    if (!started_) {
      started_ = true;
      if (const BodyMotion* rest = s.object("sponge")) rest_ = rest->pose.position;
    }
    const BodyMotion* sp = s.object("sponge");
    const BodyMotion* pn = s.object("pan");
    if (sp && pn && rest_ && dripping(s, sp->pose.position, pn->pose)) drip_time_ += dt;
  }

  void verdict(const Snapshot& s, Verdict& v) const override {
    bool inside = false;
    if (const BodyMotion* sp = s.object("sponge")) {
      const Vec3 r = sink_inverse_ * sp->pose.position;
      inside = over_sink(r) && r.z() <= 0.0;
      v.measures.push_back(limit("sponge height over the sink opening (m)", r.z(), kNone, 0.0));
    }
    if (!inside) v.reasons.push_back("the sponge is not in the sink");
    const Measure drip = limit("drip time (s)", drip_time_, kNone, th_.drip_time);
    if (!drip.ok) v.reasons.push_back("the sponge dripped for " + num(drip_time_) + " s");
    v.measures.push_back(drip);
  }

  std::vector<std::string> targets() const override { return {"sponge", "pan"}; }

 private:
  // Within the basin's opening, seen from above (`r` in the basin frame).
  bool over_sink(const Vec3& r) const {
    return std::abs(r.x()) <= geo_.sink_inner_half.x() &&
           std::abs(r.y()) <= geo_.sink_inner_half.y();
  }

  bool dripping(const Snapshot& s, const Vec3& sponge, const Pose& pan) const {
    // The column above the basin counts as the sink: water dripping there lands in it.
    const bool in_sink_column = over_sink(sink_inverse_ * sponge);
    const bool on_fixture =
        touching(s, "sponge", [](const ContactSide& o) { return o.kind == BodyKind::Fixture; });
    // Over the opening: within the inner wall, above the pan's base.
    const Vec3 rel = pan.inverse().isometry() * sponge;
    const bool over_pan = rel.head<2>().norm() <= geo_.pan_inner_radius && rel.z() > 0.0;
    // Straight up from its place the table below is wet already.
    const bool near_rest = (sponge - *rest_).head<2>().norm() <= th_.drip_rest_radius;
    return !on_fixture && !near_rest && !in_sink_column && !over_pan;
  }

  Thresholds th_;
  SceneGeometry geo_;
  Iso3 sink_inverse_;
  StepClock clock_;
  bool started_ = false;
  std::optional<Vec3> rest_;
  double drip_time_ = 0.0;
};

}  // namespace

std::unique_ptr<TaskJudge> make_move_wet_judge(const SceneSpec& scene, const Thresholds& th) {
  required_object(scene, "sponge");
  required_object(scene, "pan");
  return std::make_unique<MoveWetJudge>(scene, th);
}

}  // namespace narrate::sim::judging
