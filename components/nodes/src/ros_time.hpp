#pragma once
// Sim time as ROS 2 stamps: what every participant's sensor and viewer samples carry.

#include <narrate_msgs/Standard.h>

#include <string>

namespace narrate::nodes {

/// Sim time, s, as a ROS time (nanoseconds rounded); t must be finite and >= 0.
builtin_interfaces::msg::Time to_time(double t);
/// A ROS time as sim seconds.
double from_time(const builtin_interfaces::msg::Time& t);
/// A header stamped at sim time t in frame `frame_id`.
std_msgs::msg::Header header_of(double t, const std::string& frame_id);

}  // namespace narrate::nodes
