#pragma once
// The judgement of an episode or a static state: success, the failure flags Co and Pl, and the
// measures and reasons behind them.

#include <string>
#include <vector>

#include "narrate/sim/scenes.hpp"

namespace narrate::sim {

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

}  // namespace narrate::sim
