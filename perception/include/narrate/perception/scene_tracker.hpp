#pragma once
// The scene the planner is told with perception in the loop: every object's newest estimate, the
// objects a hand holds carried with that hand between observations (its markers are hidden
// while it is held), and how old each estimate is. Estimates in, planner objects out; no camera,
// no transport, no clock but the sim times it is given.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "narrate/core/scene.hpp"
#include "narrate/perception/scene_estimator.hpp"

namespace narrate::perception {

/// When an estimate is too old to plan on, and when a hand holds an object.
struct TrackingOptions {
  /// An object neither observed, nor carried by a hand, nor known to be hidden behind something
  /// for longer than this is stale, s (five frames at 10 Hz).
  double stale_after_s = 0.5;
  /// A gripper whose fingers stopped between these widths holds something, m (open: 0.08;
  /// fully closed, empty: 0).
  double holding_min_width_m = 0.004;
  double holding_max_width_m = 0.075;
  /// The held object is the nearest one whose frame is within this of the tool centre point, m.
  double grasp_radius_m = 0.06;
  /// While the hand is within `grasp_settle_m` of where it grasped (the fingers centring the
  /// object as they close), an observation corrects the object's offset in the hand, by at most
  /// `max_slip_m` from the offset the grasp took; after that the offset stays, m.
  double grasp_settle_m = 0.01;
  double max_slip_m = 0.02;
  /// An estimate that moves a freshly estimated object no hand holds by more than `max_jump_m`
  /// is doubted while a hand is within `touch_radius_m` of it: the object keeps its pose until
  /// `doubt_frames` estimates in a row agree on where it went (within `max_jump_m` of the
  /// first). One camera seeing one small marker of a cube may put it on the wrong face (2 cm
  /// off), the part of a sponge the hand leaves in view is fitted 2 cm off for a frame; an object
  /// that really moved is seen so again. With no hand near nothing can have moved it: an
  /// estimate less sure than the object's (from fewer cameras, or a confidence below
  /// `doubt_ratio` times the object's) is not taken for as long as it lasts, however near the
  /// pose held (a static occlusion gives the same wrong view frame after frame; one side marker
  /// of a cube under another gives its yaw a few degrees off); a surer one (more cameras, or a
  /// confidence above the object's divided by `doubt_ratio`) is taken; one as sure is taken once it
  /// repeats, as near a hand (two one-marker views of a cube 3.6 cm apart, neither surer). Near
  /// a hand, an estimate within `max_jump_m` gives the object's position, and its yaw only when
  /// it is not less sure than the surest estimate the yaw came from since the object last moved
  /// (was held, unobserved, or seen to jump).
  double max_jump_m = 0.01;
  double doubt_ratio = 0.75;
  int doubt_frames = 5;
  double touch_radius_m = 0.12;
  /// An object no hand holds rests on something: the underside of its described box lies within
  /// this of the table's top, of another object's top (a cube on a cube) or of a container's
  /// floor under it, m. An estimate that leaves it floating or sunk is never taken: one small
  /// marker seen alone may be read as another face of the cube, which puts it 2-3 cm high or low.
  /// One that is taken puts the object on that support: its height is the support's (one marker
  /// seen obliquely by one camera is 4 mm low, what it rests on is known better).
  double support_tolerance_m = 0.01;
  /// The yaw of an object that has not moved is the confidence-weighted mean of its views, the
  /// older ones weighing at most `yaw_memory` times the newest: one view of a cube's side marker
  /// is a few degrees off, a dozen of them much less; a cube that is turned is followed (a fifth
  /// of the way a frame at 4: 98 % in 2 s), one that moves starts over.
  double yaw_memory = 4.0;
};

/// An object of the cell as its description gives it: name, size, shape and parent, and for a
/// fixture its fixed pose. Movable objects get their pose from perception.
struct DescribedObject {
  ObjectState state;   ///< name, size, geometry, parent; the pose only when `fixed`
  bool fixed = false;  ///< a fixture (table, sink, stove and their frames): never estimated
  int symmetry = 1;    ///< its yaw is reported modulo 2 pi / symmetry (cubes 4), as estimated
};

/// Perception's scene over time (see the file comment). A held object keeps the offset in the
/// hand it had when the hand left the grasp place: once carried, the fingers hide most of a held
/// cube, and one camera's one marker read as another face put it 1.5-2 cm off in the hand, within
/// any bound on slip, again and again (L: the cube placed where the carried one was thought to
/// be).
/// Deterministic: the same estimates and arm states in the same order give the same objects. An
/// estimate from partial views only (ObjectEstimate::partial) of an object seen before is not
/// taken: the fit of what a hand leaves in view slides along what it hides.
class SceneTracker {
 public:
  /// `described`: every object in the order the planner lists them (a frame after its parent).
  explicit SceneTracker(std::vector<DescribedObject> described, TrackingOptions options = {});

  /// A new estimate (every camera's frame of one instant), with the arms as they were then.
  void update(const SceneEstimate& estimate, const std::vector<ArmState>& arms);
  /// The objects at sim time t for the arms as they are now: the objects seen so far (an object
  /// never seen is left out), held ones carried with their hand, each with its stamp, cameras,
  /// confidence and whether it is held or stale; fixtures from the description.
  std::vector<ObjectState> objects(double t, const std::vector<ArmState>& arms);
  /// An object not observed at sim time t is known to be hidden there (something stands in
  /// front of it in every camera that could see it): it keeps its estimate, and is not stale
  /// before `stale_after_s` from t.
  void hidden(const std::string& name, double t);
  /// The seen objects no hand holds whose newest observation is older than sim time t (the
  /// candidates for hidden()), as last estimated.
  std::vector<ObjectState> unobserved(double t) const;
  /// The object each arm holds ("" none), by arm name.
  std::map<std::string, std::string> holding() const;
  /// Estimates doubted so far (see TrackingOptions::max_jump_m).
  long doubted() const { return doubted_total_; }
  const TrackingOptions& options() const { return options_; }

 private:
  // Where a held object sits in the hand.
  struct InHand {
    Vec3 offset = Vec3::Zero();        // in the hand's yaw frame, m
    double yaw = 0.0;                  // object yaw - hand yaw, rad
    Eigen::Vector4d tilt{0, 0, 0, 1};  // the orientation with the hand's yaw taken out
  };
  struct Track {
    ObjectState state;  // the newest estimate, or where the hand carried it
    bool seen = false;
    double accounted = -1.0;      // newest time it was observed, carried or known to be hidden, s
    int doubted = 0;              // estimates in a row doubted (see TrackingOptions::max_jump_m)
    Vec3 pending = Vec3::Zero();  // where the first of them put it
    // The surest estimate the yaw came from since the object last moved: its confidence and
    // number of cameras.
    double yaw_confidence = 0.0;
    std::size_t yaw_cameras = 0;
    double yaw_weight = 0.0;  // the weight of the views the yaw is the mean of
    int symmetry = 1;         // its yaw is a yaw modulo 2 pi / symmetry
    bool held = false;
    std::string held_by;               // the arm's name ("" is the single arm's)
    InHand in_hand;                    // where it sits in the hand
    Vec3 grasp_offset = Vec3::Zero();  // in_hand.offset as the grasp took it
    Vec3 grasp_at = Vec3::Zero();      // where the hand was then, world, m
  };
  void grasp_or_release(const std::vector<ArmState>& arms);
  void carry(Track& track, const ArmState& arm) const;
  static InHand in_hand_of(const ObjectState& object, const ArmState& arm);
  // What of an estimate is taken (see TrackingOptions::max_jump_m): nothing, its position, its
  // pose as a view of an object that has not moved, or its pose as where the object went.
  enum class Taken { Nothing, Position, Pose, Moved };
  Taken weigh(Track& track, const ObjectEstimate& e, bool resting, double t,
              const std::vector<ArmState>& arms) const;
  void take_yaw(Track& track, const ObjectEstimate& e, bool moved, ObjectState& seen) const;
  std::optional<double> resting_z(const std::string& name, const ObjectEstimate& e) const;
  Track* root_of(const std::string& name);
  const ArmState* arm_named(const std::vector<ArmState>& arms, const std::string& name) const;

  TrackingOptions options_;
  std::vector<DescribedObject> described_;
  std::map<std::string, Track> tracks_;
  std::map<std::string, std::string> holding_;  // arm -> held object (a root, not a frame)
  long doubted_total_ = 0;
};

}  // namespace narrate::perception
