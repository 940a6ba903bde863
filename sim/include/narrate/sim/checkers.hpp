#pragma once
// Judging episodes (DESIGN §4): success per task from the final state (and, for the contact-rich
// and two-arm tasks, from the whole episode), and the failure flags Co (collision) and Pl
// (criteria unmet). Every threshold lives in Thresholds.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/sim/scenes.hpp"
#include "narrate/sim/world.hpp"

namespace narrate::sim {

/// Every threshold the judges use, in one place. Lengths marked "x edge" are multiples of the
/// cube edge; the rest are SI units.
struct Thresholds {
  double cube_edge = 0.04;         ///< m
  double column_xy = 0.5;          ///< x edge: a cube's xy offset from the one below
  double step_min = 0.8;           ///< x edge: height step between stacked cubes
  double step_max = 1.2;           ///< x edge
  double on_table = 0.25;          ///< x edge: |z - edge/2| of a cube "on the table"
  double adjacent = 1.6;           ///< x edge: centre distance of neighbours (pyramid, L)
  double pyramid_top_xy = 0.5;     ///< x edge: top cube from the base midpoint
  double line_angle_deg = 15.0;    ///< L: bend allowed along the line of three
  double corner_angle_deg = 90.0;  ///< L: angle at the corner
  double corner_tolerance_deg = 15.0;
  double keep_still = 0.01;            ///< m: "keep X at its original position"
  double rest_speed = 0.02;            ///< m/s: at rest
  double rest_angular_speed = 0.3;     ///< rad/s
  double clean_contact_time = 3.0;     ///< s: held sponge touching the pan
  double clean_travel = 0.3;           ///< m: sponge path while in contact
  int clean_reversals = 2;             ///< direction reversals (or one closed loop)
  double clean_segment = 0.01;         ///< m: path resolution for reversals and loops
  double clean_loop_turn_deg = 330.0;  ///< accumulated turning that counts as a closed loop
  double drip_time = 0.25;             ///< s: sponge dripping (see drip_rest_radius)
  /// m: drip time counts only while the sponge is off the table, its centre farther than this
  /// (horizontally) from where it rested, and over neither the pan's opening nor the sink's
  /// basin (the column above it); lifting straight up from its place is exempt (DESIGN §4).
  double drip_rest_radius = 0.05;
  double pan_tilt_deg = 20.0;           ///< the pan must never tilt more
  double burner_xy = 0.05;              ///< m: pan centre from the burner centre
  double support_gap = 0.01;            ///< m: "resting on" height tolerance
  double drop_time = 0.1;               ///< s: airborne and unheld counts as dropped
  double collision_impulse = 0.01;      ///< N s: summed normal impulse of one contact event
  double finger_fixture_impulse = 0.5;  ///< N s: fingertips may brush the table, not press it
  double knocked = 0.02;                ///< m: a non-target object moved this far
  double grasp_window = 1.0;            ///< s: finger contacts this close to a grasp belong to it

  /// One line per threshold: name, value, meaning.
  std::string to_string() const;
  /// (name, value) pairs, for JSON.
  std::vector<std::pair<std::string, double>> entries() const;
};

/// What the query asks for, as the judges need it.
struct TaskQuery {
  std::string stack_base = "blue_cube";
  std::vector<std::string> pyramid_base = {"red_cube", "blue_cube"};
  std::vector<std::string> keep;  ///< objects to leave where they were
};

/// Reads the query for a task: the base cube ("on top of the blue one"), the pyramid's base
/// ("red and blue cube at the base"), and "keep X at its original position". Throws InputError
/// when a cube task's query does not decide its base.
TaskQuery parse_query(Task task, std::string_view query);

/// A measured quantity behind a verdict, with the limits it was held to (NaN: no limit).
struct Measure {
  std::string name;
  double value = 0.0;
  double min = 0.0;
  double max = 0.0;
  bool ok = true;
};

/// The judgement of one episode or state.
struct Verdict {
  Task task = Task::Stack;
  bool success = false;
  bool collision = false;  ///< Co
  bool planning = false;   ///< Pl: success criteria unmet
  std::vector<Measure> measures;
  std::vector<std::string> reasons;     ///< why the criteria are unmet
  std::vector<std::string> collisions;  ///< what collided (Co)
};

/// One object's pose in a static state.
struct ObjectPose {
  std::string name;
  Pose pose;
};

/// A static world state (objects at rest), optionally with the starting poses.
struct StaticState {
  std::vector<ObjectPose> objects;
  std::vector<ObjectPose> initial;
};

/// Judges a static state of a cube task (stack, pyramid, l). Throws InputError on another task or
/// when a cube the task needs is missing.
Verdict check_static(Task task, const TaskQuery& query, const StaticState& state,
                     const Thresholds& thresholds = {});

/// Watches an episode step by step and judges it at the end: success from the final snapshot
/// and the accumulated history, Co from contacts and object motion, Pl = not success.
class EpisodeMonitor {
 public:
  EpisodeMonitor(const SceneSpec& scene, TaskQuery query, Thresholds thresholds = {});
  /// Feed every physics step (contacts are per step); the first call sets the initial poses.
  void observe(const Snapshot& snapshot);
  /// The verdict at the last observed snapshot.
  Verdict verdict() const;
  /// Objects the task may move (all others count as knocked beyond `knocked`).
  const std::vector<std::string>& targets() const { return targets_; }

 private:
  struct ContactEvent {
    std::string robot, link, other;
    BodyKind other_kind = BodyKind::Object;
    bool finger = false;
    double start = 0.0, end = 0.0, impulse = 0.0;
  };
  struct Grasp {
    std::string robot, object;
    double start = 0.0, end = 0.0;
  };

  bool grasped_by_any(const Snapshot& s, const std::string& object) const;

  SceneSpec scene_;
  TaskQuery query_;
  Thresholds th_;
  std::vector<std::string> targets_;
  bool started_ = false;
  Snapshot first_, last_;
  std::vector<ContactEvent> open_events_, events_;
  std::vector<Grasp> open_grasps_, grasps_;
  double max_knock_ = 0.0;
  std::string max_knock_object_;
  // Clean
  double clean_contact_time_ = 0.0, clean_travel_ = 0.0, clean_turn_ = 0.0, clean_max_turn_ = 0.0;
  int clean_reversals_ = 0;
  std::optional<Vec3> clean_anchor_;
  std::optional<Vec3> clean_dir_;
  // Move Wet
  double drip_time_ = 0.0;
  // Cook Steak
  double max_tilt_ = 0.0, unheld_airborne_ = 0.0, longest_unheld_airborne_ = 0.0;
  double pan_on_burner_since_ = -1.0, steak_in_pan_since_ = -1.0;
};

}  // namespace narrate::sim
