#include "narrate/runner/verdict.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "narrate/core/error.hpp"

namespace narrate::runner {

nlohmann::json verdict_json(const RunResult& r, const std::string& task, unsigned seed) {
  using nlohmann::json;
  json objects = json::object();
  for (const auto& [name, p] : r.final_objects) objects[name] = {p[0], p[1], p[2]};
  json measures = json::object();
  for (const auto& [name, v] : r.measures)
    measures[name] = std::isfinite(v) ? json(v) : json(nullptr);
  const auto& st = r.statistics;
  std::vector<double> times = st.mpc.solve_times;
  std::sort(times.begin(), times.end());
  json j = {
      {"task", task},
      {"seed", seed},
      {"success", r.success},
      {"collision", r.collision},
      {"planning_failure", r.planning_failure},
      {"code_failure", r.code_failure},
      {"time_s", r.time_s},
      {"ee_distance_m", r.ee_distance_m},
      {"ee_distance_per_arm_m", r.ee_distance_per_arm_m},
      {"steps_done", r.steps_done},
      {"steps_total", r.steps_total},
      {"reasons", r.reasons},
      {"measures", measures},
      {"final_objects", objects},
      {"mpc",
       {{"solves", st.mpc.solves},
        {"holds", st.mpc.holds},
        {"solve_ms_median", times.empty() ? 0.0 : times[times.size() / 2] * 1e3},
        {"solve_ms_p99",
         times.empty() ? 0.0 : times[std::min(times.size() - 1, times.size() * 99 / 100)] * 1e3}}},
      {"tracking_rms_mm", st.tracking_rms() * 1e3},
      {"tracking_max_mm", st.tracking_max * 1e3},
      {"real_time_factor", r.real_time_factor},
      {"designer", r.designer},
      {"query", r.query},
      {"plan", r.plan},
      {"bad_commands", r.bad_commands}};
  if (r.perception) j["perception"] = perception_json(*r.perception);
  if (r.hardware) j["hardware"] = hardware_json(*r.hardware);
  return j;
}

nlohmann::json hardware_json(const HardwareFigures& f) {
  return {{"period_ms", f.period_ms},
          {"latency_ms", f.latency_ms},
          {"jitter_ms", f.jitter_ms},
          {"loss", f.loss},
          {"max_missed", f.max_missed},
          {"cycles", f.cycles},
          {"answers", f.answers},
          {"answer_ms_median", f.answer_ms_median},
          {"answer_ms_p99", f.answer_ms_p99},
          {"answer_ms_max", f.answer_ms_max},
          {"missed", f.missed},
          {"longest_miss", f.longest_miss},
          {"late", f.late},
          {"lost", f.lost},
          {"bad_commands", f.bad},
          {"overruns", f.overruns},
          {"reflexes", f.reflexes},
          {"reflex", f.reflex}};
}

namespace {

nlohmann::json cameras_json(const std::vector<CalibratedCamera>& cameras) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& c : cameras)
    out.push_back({{"camera", c.camera},
                   {"position_m", c.position},
                   {"orientation_xyzw", c.orientation},
                   {"reprojection_px", c.reprojection_px}});
  return out;
}

// "cameras" of perception figures; throws InputError naming the entry and key.
std::vector<CalibratedCamera> cameras_from_json(const nlohmann::json& j) {
  if (!j.is_array()) throw InputError("perception figures: \"cameras\" is not a list");
  std::vector<CalibratedCamera> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string at = "perception figures: cameras[" + std::to_string(i) + "]";
    try {
      CalibratedCamera c;
      c.camera = j[i].at("camera").get<std::string>();
      const auto p = j[i].at("position_m").get<std::vector<double>>();
      const auto q = j[i].at("orientation_xyzw").get<std::vector<double>>();
      if (p.size() != 3 || q.size() != 4)
        throw InputError(at + ": position_m needs 3 numbers, orientation_xyzw 4");
      std::copy(p.begin(), p.end(), c.position);
      std::copy(q.begin(), q.end(), c.orientation);
      c.reprojection_px = j[i].at("reprojection_px").get<double>();
      out.push_back(c);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(at + ": " + e.what());
    }
  }
  return out;
}

}  // namespace

nlohmann::json perception_json(const PerceptionFigures& f) {
  return {{"frames", f.frames},
          {"rejected_frames", f.rejected_frames},
          {"overtaken_frames", f.overtaken_frames},
          {"latency_ms_median", f.latency_ms_median},
          {"latency_ms_p99", f.latency_ms_p99},
          {"position_error_mm_median", f.error_mm_median},
          {"position_error_mm_max", f.error_mm_max},
          {"position_error_samples", f.error_samples},
          {"worst_object", f.worst_object},
          {"yaw_error_deg_median", f.yaw_error_deg_median},
          {"yaw_error_deg_max", f.yaw_error_deg_max},
          {"worst_yaw_object", f.worst_yaw_object},
          {"stale_waits", f.stale_waits},
          {"cameras", cameras_json(f.cameras)},
          {"calibration", f.calibration},
          {"planned_on", f.planned_on_estimate ? "estimated" : "ground_truth"}};
}

PerceptionFigures perception_from_json(const nlohmann::json& j) {
  PerceptionFigures f;
  auto take = [&](const char* key, auto& field, const char* kind) {
    if (!j.contains(key)) return;
    try {
      field = j.at(key).get<std::decay_t<decltype(field)>>();
    } catch (const nlohmann::json::exception&) {
      throw InputError(std::string("perception figures: \"") + key + "\" is " +
                       j.at(key).type_name() + ", not a " + kind);
    }
  };
  if (!j.is_object()) throw InputError("perception figures: not a JSON object");
  take("frames", f.frames, "number");
  take("rejected_frames", f.rejected_frames, "number");
  take("overtaken_frames", f.overtaken_frames, "number");
  take("latency_ms_median", f.latency_ms_median, "number");
  take("latency_ms_p99", f.latency_ms_p99, "number");
  take("position_error_mm_median", f.error_mm_median, "number");
  take("position_error_mm_max", f.error_mm_max, "number");
  take("position_error_samples", f.error_samples, "number");
  take("worst_object", f.worst_object, "string");
  take("yaw_error_deg_median", f.yaw_error_deg_median, "number");
  take("yaw_error_deg_max", f.yaw_error_deg_max, "number");
  take("worst_yaw_object", f.worst_yaw_object, "string");
  take("stale_waits", f.stale_waits, "number");
  take("calibration", f.calibration, "list of strings");
  if (j.contains("cameras")) f.cameras = cameras_from_json(j.at("cameras"));
  std::string planned_on = "estimated";
  take("planned_on", planned_on, "string");
  f.planned_on_estimate = planned_on != "ground_truth";
  return f;
}

}  // namespace narrate::runner
