// The judges' thresholds printed: names, values and what each one means.

#include "narrate/sim/thresholds.hpp"

#include <map>
#include <sstream>

namespace narrate::sim {

std::vector<std::pair<std::string, double>> Thresholds::entries() const {
  return {{"cube_edge", cube_edge},
          {"column_xy", column_xy},
          {"step_min", step_min},
          {"step_max", step_max},
          {"on_table", on_table},
          {"adjacent", adjacent},
          {"pyramid_top_xy", pyramid_top_xy},
          {"line_angle_deg", line_angle_deg},
          {"corner_angle_deg", corner_angle_deg},
          {"corner_tolerance_deg", corner_tolerance_deg},
          {"keep_still", keep_still},
          {"rest_speed", rest_speed},
          {"rest_angular_speed", rest_angular_speed},
          {"clean_contact_time", clean_contact_time},
          {"clean_travel", clean_travel},
          {"clean_reversals", static_cast<double>(clean_reversals)},
          {"clean_segment", clean_segment},
          {"clean_reversal_turn_deg", clean_reversal_turn_deg},
          {"clean_loop_turn_deg", clean_loop_turn_deg},
          {"drip_time", drip_time},
          {"drip_rest_radius", drip_rest_radius},
          {"pan_tilt_deg", pan_tilt_deg},
          {"burner_xy", burner_xy},
          {"burner_tilt_deg", burner_tilt_deg},
          {"support_gap", support_gap},
          {"drop_time", drop_time},
          {"collision_impulse", collision_impulse},
          {"finger_fixture_impulse", finger_fixture_impulse},
          {"knocked", knocked},
          {"grasp_window", grasp_window}};
}

std::string Thresholds::to_string() const {
  const std::map<std::string, std::string> meaning = {
      {"cube_edge", "m, cube edge"},
      {"column_xy", "x edge, stack: xy offset from the cube below"},
      {"step_min", "x edge, height step between stacked cubes, at least"},
      {"step_max", "x edge, ... at most"},
      {"on_table", "x edge, |z - edge/2| of a cube on the table"},
      {"adjacent", "x edge, centre distance of neighbours (pyramid base, L)"},
      {"pyramid_top_xy", "x edge, pyramid top from the base midpoint"},
      {"line_angle_deg", "deg, L: bend of the line of three"},
      {"corner_angle_deg", "deg, L: corner angle"},
      {"corner_tolerance_deg", "deg, L: corner tolerance"},
      {"keep_still", "m, 'keep X at its original position'"},
      {"rest_speed", "m/s, at rest"},
      {"rest_angular_speed", "rad/s, at rest"},
      {"clean_contact_time", "s, clean: held sponge touching the pan"},
      {"clean_travel", "m, clean: sponge path in contact"},
      {"clean_reversals", "clean: direction reversals (or one closed loop)"},
      {"clean_segment", "m, clean: path resolution"},
      {"clean_reversal_turn_deg", "deg, clean: a turn between segments beyond this reverses"},
      {"clean_loop_turn_deg", "deg, clean: turning that closes a loop"},
      {"drip_time",
       "s, move wet: sponge dripping (off the table, away from its place, over neither pan opening "
       "nor sink), at most"},
      {"drip_rest_radius",
       "m, move wet: drip counts only this far (horizontally) from where the sponge rested"},
      {"pan_tilt_deg", "deg, cook steak: pan tilt, at most"},
      {"burner_xy", "m, cook steak: pan centre from the burner centre"},
      {"burner_tilt_deg", "deg, cook steak: tilt of the pan resting on the burner, at most"},
      {"support_gap", "m, resting-on height tolerance"},
      {"drop_time", "s, airborne and unheld = dropped"},
      {"collision_impulse", "N s, Co: impulse of one contact event"},
      {"finger_fixture_impulse", "N s, Co: a finger pressing on the table or a fixture"},
      {"knocked", "m, Co: a non-target object moved"},
      {"grasp_window",
       "s, an arm's contacts with an object this close to its grasp of it belong to it"}};
  std::ostringstream s;
  for (const auto& [name, value] : entries()) {
    s << name << " = " << value;
    const auto it = meaning.find(name);
    if (it != meaning.end()) s << "   # " << it->second;
    s << "\n";
  }
  return s.str();
}

}  // namespace narrate::sim
