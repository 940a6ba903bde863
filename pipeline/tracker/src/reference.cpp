#include "narrate/tracker/reference.hpp"

#include <cmath>

namespace narrate::tracker {

std::string ReferencePlan::validate() const {
  if (!(std::isfinite(t0))) return "t0 is not finite";
  if (!(std::isfinite(dt) && dt > 0.0)) return "dt must be > 0";
  if (positions.size() < 2)
    return "a plan needs at least 2 points, found " + std::to_string(positions.size());
  if (yaws.size() != positions.size())
    return "yaws has " + std::to_string(yaws.size()) + " values for " +
           std::to_string(positions.size()) + " positions";
  for (std::size_t k = 0; k < positions.size(); ++k) {
    if (!positions[k].allFinite()) return "positions[" + std::to_string(k) + "] is not finite";
    if (!std::isfinite(yaws[k])) return "yaws[" + std::to_string(k) + "] is not finite";
  }
  return {};
}

CartesianReference sample(const ReferencePlan& plan, double t) {
  CartesianReference r;
  const std::size_t last = plan.positions.size() - 1;
  const double s = (t - plan.t0) / plan.dt;
  if (s <= 0.0) {
    r.position = plan.positions.front();
    r.yaw = plan.yaws.front();
    const std::size_t k = 0;
    r.velocity = (plan.positions[k + 1] - plan.positions[k]) / plan.dt;
    r.yaw_rate = (plan.yaws[k + 1] - plan.yaws[k]) / plan.dt;
    return r;
  }
  if (s >= static_cast<double>(last)) {
    r.position = plan.positions.back();
    r.yaw = plan.yaws.back();
    r.beyond_end = true;
    return r;
  }
  const auto k = static_cast<std::size_t>(s);
  const double a = s - static_cast<double>(k);
  r.velocity = (plan.positions[k + 1] - plan.positions[k]) / plan.dt;
  r.yaw_rate = (plan.yaws[k + 1] - plan.yaws[k]) / plan.dt;
  r.position = plan.positions[k] + a * (plan.positions[k + 1] - plan.positions[k]);
  r.yaw = plan.yaws[k] + a * (plan.yaws[k + 1] - plan.yaws[k]);
  return r;
}

}  // namespace narrate::tracker
