#pragma once
// The verdict object `narrate run --json`, `narrate node sim --json` and `narrate launch --json`
// print as their last stdout line.

#include <nlohmann/json.hpp>
#include <string>

#include "narrate/runner/in_process.hpp"

namespace narrate::runner {

/// {"task", "seed", "success", "collision", "planning_failure", "code_failure", "time_s",
/// "ee_distance_m" (summed over the arms), "ee_distance_per_arm_m" ({"left": m, "right": m}),
/// "final_objects", "reasons", "measures", "mpc", ...}.
nlohmann::json verdict_json(const RunResult& r, const std::string& task, unsigned seed);

}  // namespace narrate::runner
