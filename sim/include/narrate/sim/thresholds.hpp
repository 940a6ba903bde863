#pragma once
// Every threshold the episode judges use (DESIGN §4), in one place; `narrate sim thresholds`
// and `narrate bench` print them.

#include <string>
#include <utility>
#include <vector>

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
  double keep_still = 0.01;                ///< m: "keep X at its original position"
  double rest_speed = 0.02;                ///< m/s: at rest
  double rest_angular_speed = 0.3;         ///< rad/s
  double clean_contact_time = 3.0;         ///< s: held sponge touching the pan
  double clean_travel = 0.3;               ///< m: sponge path while in contact
  int clean_reversals = 2;                 ///< direction reversals (or one closed loop)
  double clean_segment = 0.01;             ///< m: path resolution for reversals and loops
  double clean_reversal_turn_deg = 120.0;  ///< a turn between segments beyond this reverses
  double clean_loop_turn_deg = 330.0;      ///< accumulated turning that counts as a closed loop
  double drip_time = 0.25;                 ///< s: sponge dripping (see drip_rest_radius)
  /// m: drip time counts only while the sponge is off the table, its centre farther than this
  /// (horizontally) from where it rested, and over neither the pan's opening nor the sink's
  /// basin (the column above it); lifting straight up from its place is exempt (DESIGN §4).
  double drip_rest_radius = 0.05;
  double pan_tilt_deg = 20.0;           ///< the pan must never tilt more
  double burner_xy = 0.05;              ///< m: pan centre from the burner centre
  double burner_tilt_deg = 10.0;        ///< the pan resting on the burner tilts at most this
  double support_gap = 0.01;            ///< m: "resting on" height tolerance
  double drop_time = 0.1;               ///< s: airborne and unheld counts as dropped
  double collision_impulse = 0.01;      ///< N s: summed normal impulse of one contact event
  double finger_fixture_impulse = 0.5;  ///< N s: fingertips may brush the table, not press it
  double knocked = 0.02;                ///< m: a non-target object moved this far
  /// s: an arm's contacts with an object this close to its grasp of that object belong to it
  double grasp_window = 1.0;

  /// One line per threshold: name, value, meaning.
  std::string to_string() const;
  /// (name, value) pairs, for JSON.
  std::vector<std::pair<std::string, double>> entries() const;
};

}  // namespace narrate::sim
