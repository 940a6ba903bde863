// Clean: the held sponge rubs the pan long enough, far enough and back and forth (or round).

#include <cmath>
#include <optional>

#include "judges/judges.hpp"
#include "judges/support.hpp"
#include "narrate/sim/contact_monitor.hpp"

namespace narrate::sim::judging {
namespace {

class CleanJudge : public TaskJudge {
 public:
  explicit CleanJudge(const Thresholds& th)
      : th_(th), reversal_cos_(std::cos(th.clean_reversal_turn_deg * kDeg)) {}

  void observe(const Snapshot& s) override {
    const double dt = clock_.step(s.t);
    const BodyMotion* sp = s.object("sponge");
    const BodyMotion* pn = s.object("pan");
    const bool in_contact =
        sp && pn && touching(s, "sponge", [](const ContactSide& o) { return o.body == "pan"; });
    if (!in_contact || !grasped(s, "sponge")) {
      anchor_.reset();
      return;
    }
    contact_time_ += dt;
    // The sponge's path relative to the pan, in the table plane.
    stroke(Vec3(sp->pose.position.x() - pn->pose.position.x(),
                sp->pose.position.y() - pn->pose.position.y(), 0.0));
  }

  void verdict(const Snapshot&, Verdict& v) const override {
    const std::size_t first = v.measures.size();
    v.measures.push_back(
        limit("held sponge on the pan (s)", contact_time_, th_.clean_contact_time, kNone));
    v.measures.push_back(limit("sponge path on the pan (m)", travel_, th_.clean_travel, kNone));
    Measure rev = limit("direction reversals", reversals_, kNone, kNone);
    Measure loop = limit("largest turn (deg)", max_turn_ / kDeg, kNone, kNone);
    const bool pattern =
        reversals_ >= th_.clean_reversals || max_turn_ / kDeg >= th_.clean_loop_turn_deg;
    rev.ok = loop.ok = pattern;
    v.measures.push_back(rev);
    v.measures.push_back(loop);
    for (std::size_t i = first; i < v.measures.size(); ++i)
      if (!v.measures[i].ok)
        v.reasons.push_back("clean: " + v.measures[i].name + " = " + num(v.measures[i].value));
  }

  std::vector<std::string> targets() const override { return {"sponge"}; }

 private:
  // One more point of the path: every `clean_segment` of it is a segment, a sharp turn between
  // two segments a reversal, and the turning in between accumulates towards a loop.
  void stroke(const Vec3& p) {
    if (!anchor_) {
      anchor_ = p;
      return;
    }
    if ((p - *anchor_).norm() < th_.clean_segment) return;
    const Vec3 step = p - *anchor_;
    travel_ += step.norm();
    const Vec3 d = step.normalized();
    if (dir_) {
      const double c = d.dot(*dir_);
      if (c < reversal_cos_) {
        ++reversals_;
        turn_ = 0.0;
      } else {
        turn_ += std::atan2(dir_->cross(d).z(), c);
        max_turn_ = std::max(max_turn_, std::abs(turn_));
      }
    }
    dir_ = d;
    anchor_ = p;
  }

  Thresholds th_;
  double reversal_cos_;
  StepClock clock_;
  double contact_time_ = 0.0, travel_ = 0.0, turn_ = 0.0, max_turn_ = 0.0;
  int reversals_ = 0;
  std::optional<Vec3> anchor_;
  std::optional<Vec3> dir_;
};

}  // namespace

std::unique_ptr<TaskJudge> make_clean_judge(const SceneSpec& scene, const Thresholds& th) {
  required_object(scene, "sponge");
  required_object(scene, "pan");
  return std::make_unique<CleanJudge>(th);
}

}  // namespace narrate::sim::judging
