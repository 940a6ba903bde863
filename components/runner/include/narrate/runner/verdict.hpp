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

/// The verdict's "perception" object: {"frames", "rejected_frames", "latency_ms_median",
/// "latency_ms_p99", "position_error_mm_median", "position_error_mm_max",
/// "position_error_samples", "worst_object", "stale_waits", "calibration", "planned_on"}.
nlohmann::json perception_json(const PerceptionFigures& f);
/// The robot side's figures on its own clock, as the verdict's "hardware" object.
nlohmann::json hardware_json(const HardwareFigures& f);
/// The figures of a "perception" object (what the perception participant reports); a field it
/// lacks keeps its default. Throws InputError naming the field of the wrong type.
PerceptionFigures perception_from_json(const nlohmann::json& j);

}  // namespace narrate::runner
