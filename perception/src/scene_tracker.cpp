#include "narrate/perception/scene_tracker.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace narrate::perception {
namespace {

Eigen::Quaterniond quaternion(const Eigen::Vector4d& xyzw) {
  return Eigen::Quaterniond(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
}

Eigen::Vector4d xyzw(const Eigen::Quaterniond& q) { return {q.x(), q.y(), q.z(), q.w()}; }

Eigen::Quaterniond about_z(double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
}

}  // namespace

SceneTracker::SceneTracker(std::vector<DescribedObject> described, TrackingOptions options)
    : options_(options), described_(std::move(described)) {
  for (const auto& d : described_) {
    if (d.fixed) continue;
    Track& track = tracks_[d.state.name];
    track.state = d.state;
    track.symmetry = std::max(1, d.symmetry);
  }
}

const ArmState* SceneTracker::arm_named(const std::vector<ArmState>& arms,
                                        const std::string& name) const {
  for (const auto& a : arms)
    if (a.name == name) return &a;
  return nullptr;
}

SceneTracker::Track* SceneTracker::root_of(const std::string& name) {
  const auto it = tracks_.find(name);
  if (it == tracks_.end()) return nullptr;
  const std::string& parent = it->second.state.parent;
  if (parent.empty()) return &it->second;
  const auto p = tracks_.find(parent);
  return p == tracks_.end() ? &it->second : &p->second;
}

SceneTracker::InHand SceneTracker::in_hand_of(const ObjectState& object, const ArmState& arm) {
  const Eigen::Quaterniond hand_yaw = about_z(arm.psi);
  InHand h;
  h.offset = hand_yaw.inverse() * (object.position - arm.position);
  h.yaw = std::remainder(object.psi - arm.psi, 2.0 * M_PI);
  h.tilt = xyzw(hand_yaw.inverse() * quaternion(object.orientation));
  return h;
}

void SceneTracker::carry(Track& track, const ArmState& arm) const {
  const Eigen::Quaterniond hand_yaw = about_z(arm.psi);
  track.state.position = arm.position + hand_yaw * track.in_hand.offset;
  track.state.psi = std::remainder(arm.psi + track.in_hand.yaw, 2.0 * M_PI);
  track.state.orientation = xyzw(hand_yaw * quaternion(track.in_hand.tilt));
}

void SceneTracker::grasp_or_release(const std::vector<ArmState>& arms) {
  for (const auto& arm : arms) {
    const bool closed_on_something = arm.gripper_width > options_.holding_min_width_m &&
                                     arm.gripper_width < options_.holding_max_width_m;
    const auto held = holding_.find(arm.name);
    if (!closed_on_something && held != holding_.end()) {
      for (auto& [name, track] : tracks_)
        if (track.held && track.held_by == arm.name) track.held = false;
      holding_.erase(held);
    } else if (closed_on_something && held == holding_.end()) {
      // The object between the fingers: the nearest seen one to the tool centre point.
      Track* nearest = nullptr;
      double best = options_.grasp_radius_m;
      for (auto& [name, track] : tracks_) {
        const double d = (track.state.position - arm.position).norm();
        if (track.seen && !track.held && d < best) best = d, nearest = &track;
      }
      if (!nearest) continue;
      Track* root = root_of(nearest->state.name);
      const std::string object = root->state.name;
      holding_[arm.name] = object;
      for (auto& [name, track] : tracks_) {
        if (name != object && track.state.parent != object) continue;
        track.held = true;
        track.held_by = arm.name;
        track.in_hand = in_hand_of(track.state, arm);
        track.grasp_offset = track.in_hand.offset;
        track.grasp_at = arm.position;
      }
    }
  }
}

namespace {

// The heights an object standing on `s` may rest at (its top, a container's floor, a basin's
// bottom), world z, m; none when the point xy with a margin is not over its footprint.
std::vector<double> rest_heights(const ObjectState& s, const Vec3& at, double margin) {
  const Box& b = s.geometry.box;
  if (!b.described()) return {};
  const Eigen::Vector2d d = Eigen::Rotation2Dd(-s.psi) * (at - s.position).head<2>();
  const Eigen::Vector2d q = (d - b.centre.head<2>()).cwiseAbs();
  if (q.x() > b.half_extents.x() + margin || q.y() > b.half_extents.y() + margin) return {};
  std::vector<double> h{s.position.z() + b.centre.z() + b.half_extents.z()};
  if (s.geometry.floor_height > 0.0) h.push_back(s.position.z() + s.geometry.floor_height);
  const Box& basin = s.geometry.basin;
  if (basin.described()) h.push_back(s.position.z() + basin.centre.z() - basin.half_extents.z());
  return h;
}

}  // namespace

std::optional<double> SceneTracker::resting_z(const std::string& name,
                                              const ObjectEstimate& e) const {
  const auto self = std::find_if(described_.begin(), described_.end(),
                                 [&](const DescribedObject& d) { return d.state.name == name; });
  if (self == described_.end() || !self->state.geometry.box.described()) return e.position.z();
  const Box& box = self->state.geometry.box;
  const double below = box.centre.z() - box.half_extents.z();  // underside, object frame
  const double underside = e.position.z() + below;
  std::optional<double> best;
  auto rests_on = [&](const ObjectState& s) {
    if (s.name == name || !s.parent.empty()) return;
    for (double h : rest_heights(s, e.position, self->state.size / 2))
      if (std::abs(underside - h) <= options_.support_tolerance_m &&
          (!best || std::abs(underside - h) < std::abs(underside - *best)))
        best = h;
  };
  for (const auto& d : described_)
    if (d.fixed) rests_on(d.state);
  for (const auto& [other, track] : tracks_)
    if (track.seen && !track.held) rests_on(track.state);
  if (!best) return std::nullopt;
  return *best - below;
}

namespace {

// Fewer cameras than, or a confidence below `ratio` times, those of the estimate held.
bool less_sure_than(const ObjectEstimate& e, std::size_t cameras, double confidence, double ratio) {
  return e.cameras.size() < cameras || e.confidence < ratio * confidence;
}

}  // namespace

SceneTracker::Taken SceneTracker::weigh(Track& track, const ObjectEstimate& e, bool resting,
                                        double t, const std::vector<ArmState>& arms) const {
  // A partial view (a hand over the object) says less than the estimate held: it neither moves
  // a free object nor corrects where a held one sits in the hand.
  if (e.partial && track.seen) {
    track.doubted = 0;
    return Taken::Nothing;
  }
  if (!resting) {
    track.doubted = 0;
    return Taken::Nothing;
  }
  const bool fresh = track.seen && t - track.accounted <= options_.stale_after_s;
  if (track.held || !fresh) {
    track.doubted = 0;
    return Taken::Moved;
  }
  const bool jumped = (e.position - track.state.position).norm() > options_.max_jump_m;
  const double ratio = options_.doubt_ratio;
  const bool less_sure =
      less_sure_than(e, track.state.cameras.size(), track.state.confidence, ratio);
  const bool surer = e.cameras.size() > track.state.cameras.size() ||
                     ratio * e.confidence > track.state.confidence;
  const bool touched = std::any_of(arms.begin(), arms.end(), [&](const ArmState& a) {
    return (a.position - track.state.position).norm() < options_.touch_radius_m;
  });
  // Nothing moves an object no hand is near: a less sure view of it says nothing new, however
  // often, near the pose held or not; a surer one is taken.
  if (!touched && (less_sure || surer)) {
    track.doubted = 0;
    return less_sure ? Taken::Nothing : Taken::Pose;
  }
  if (!jumped) {
    // Near a hand the object may have been nudged: where it is seen is taken, its yaw only
    // from a view as sure as the surest the yaw came from since the object last moved (one side
    // marker of a cube under another gives its yaw 5-8 deg off; a chain of views each a little
    // less sure than the last would let it in).
    track.doubted = 0;
    return less_sure_than(e, track.yaw_cameras, track.yaw_confidence, ratio) ? Taken::Position
                                                                             : Taken::Pose;
  }
  // Near a hand, or as sure as the estimate held, a jump is taken once it repeats:
  // doubt_frames estimates in a row that agree with the first of them (a hand passing over the
  // object skews one frame's view of it; one marker seen by one camera may be read as another
  // face frame after frame, as surely as the right one was).
  if (track.doubted == 0 || (e.position - track.pending).norm() > options_.max_jump_m) {
    track.doubted = 0;
    track.pending = e.position;
  }
  if (++track.doubted < options_.doubt_frames) return Taken::Nothing;
  track.doubted = 0;
  return Taken::Moved;
}

void SceneTracker::update(const SceneEstimate& estimate, const std::vector<ArmState>& arms) {
  grasp_or_release(arms);
  for (auto& [name, track] : tracks_) {
    const ObjectEstimate* e = estimate.find(name);
    if (!e) continue;
    // A free object rests on something (nullopt: the estimate leaves it floating or sunk).
    const bool free = !track.held && track.state.parent.empty();
    const std::optional<double> rest = free ? resting_z(name, *e) : e->position.z();
    const Taken taken = weigh(track, *e, rest.has_value(), estimate.stamp, arms);
    if (taken == Taken::Nothing) {
      ++doubted_total_;
      track.accounted = std::max(track.accounted, e->stamp);  // something is seen there
      continue;
    }
    ObjectState seen = track.state;
    seen.position = e->position;
    seen.position.z() = *rest;
    if (taken != Taken::Position) {
      seen.psi = e->yaw;
      seen.orientation = xyzw(e->orientation);
    }
    seen.stamp = e->stamp;
    seen.confidence = e->confidence;
    seen.cameras = e->cameras;
    const ArmState* hand = track.held ? arm_named(arms, track.held_by) : nullptr;
    if (hand) {
      // Held: while the hand is still where it grasped (the fingers centring the object as they
      // close), what is seen corrects the offset, by at most max_slip_m; once it has moved
      // away, the object stays where the grasp put it in the hand (see the class comment), and
      // its yaw is as sure as the view that put it there.
      if ((hand->position - track.grasp_at).norm() <= options_.grasp_settle_m) {
        const InHand observed = in_hand_of(seen, *hand);
        if ((observed.offset - track.grasp_offset).norm() <= options_.max_slip_m) {
          track.in_hand = observed;
          track.yaw_confidence = track.yaw_weight = e->confidence;
          track.yaw_cameras = e->cameras.size();
        }
      }
      track.state.confidence = seen.confidence;
      track.state.cameras = seen.cameras;
    } else {
      if (taken != Taken::Position) take_yaw(track, *e, taken == Taken::Moved, seen);
      track.state = seen;
    }
    track.seen = true;
    track.accounted = std::max(track.accounted, e->stamp);
  }
}

void SceneTracker::take_yaw(Track& track, const ObjectEstimate& e, bool moved,
                            ObjectState& seen) const {
  if (moved) {
    track.yaw_confidence = track.yaw_weight = 0.0;
    track.yaw_cameras = 0;
  }
  track.yaw_confidence = std::max(track.yaw_confidence, e.confidence);
  track.yaw_cameras = std::max(track.yaw_cameras, e.cameras.size());
  const double older = std::min(track.yaw_weight, options_.yaw_memory * e.confidence);
  const double w = older + e.confidence > 0.0 ? e.confidence / (older + e.confidence) : 1.0;
  track.yaw_weight = older + e.confidence;
  // Turned from what this view says to the mean, the same way the shape's symmetry allows.
  const double off = std::remainder(e.yaw - track.state.psi, 2.0 * M_PI / track.symmetry);
  const double correction = -(1.0 - w) * off;
  seen.psi = wrap_yaw(e.yaw + correction, track.symmetry);
  seen.orientation = xyzw(about_z(correction) * e.orientation);
}

void SceneTracker::hidden(const std::string& name, double t) {
  const auto it = tracks_.find(name);
  if (it != tracks_.end() && it->second.seen)
    it->second.accounted = std::max(it->second.accounted, t);
}

std::vector<ObjectState> SceneTracker::objects(double t, const std::vector<ArmState>& arms) {
  grasp_or_release(arms);
  std::vector<ObjectState> out;
  for (const auto& d : described_) {
    if (d.fixed) {
      out.push_back(d.state);
      continue;
    }
    Track& track = tracks_.at(d.state.name);
    if (!track.seen) continue;
    const ArmState* hand = track.held ? arm_named(arms, track.held_by) : nullptr;
    if (hand) {
      carry(track, *hand);
      track.state.psi = wrap_yaw(track.state.psi, d.symmetry);
      track.state.stamp = t;  // the hand moved it now
      track.accounted = t;
    }
    ObjectState o = track.state;
    o.held = hand != nullptr;
    o.stale = !o.held && t - track.accounted > options_.stale_after_s;
    out.push_back(std::move(o));
  }
  return out;
}

std::vector<ObjectState> SceneTracker::unobserved(double t) const {
  std::vector<ObjectState> out;
  for (const auto& d : described_) {
    if (d.fixed) continue;
    const Track& track = tracks_.at(d.state.name);
    if (track.seen && !track.held && track.state.stamp < t) out.push_back(track.state);
  }
  return out;
}

std::map<std::string, std::string> SceneTracker::holding() const { return holding_; }

}  // namespace narrate::perception
