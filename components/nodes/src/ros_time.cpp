#include "ros_time.hpp"

#include <cmath>
#include <cstdint>

#include "narrate/core/error.hpp"

namespace narrate::nodes {

builtin_interfaces::msg::Time to_time(double t) {
  if (!std::isfinite(t) || t < 0.0) throw InputError("stamp: " + std::to_string(t) + " s");
  auto sec = static_cast<std::int64_t>(std::floor(t));
  auto ns = static_cast<std::int64_t>(std::llround((t - static_cast<double>(sec)) * 1e9));
  if (ns >= 1000000000) ++sec, ns -= 1000000000;
  builtin_interfaces::msg::Time out;
  out.sec(static_cast<std::int32_t>(sec));
  out.nanosec(static_cast<std::uint32_t>(ns));
  return out;
}

double from_time(const builtin_interfaces::msg::Time& t) {
  return static_cast<double>(t.sec()) + static_cast<double>(t.nanosec()) * 1e-9;
}

std_msgs::msg::Header header_of(double t, const std::string& frame_id) {
  std_msgs::msg::Header h;
  h.stamp(to_time(t));
  h.frame_id(frame_id);
  return h;
}

}  // namespace narrate::nodes
