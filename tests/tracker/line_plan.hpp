#pragma once
// An MPC-like reference for tracker tests: a straight line towards a target at constant speed,
// 16 points 50 ms apart, as the Trajectory Generator would replan it every 50 ms.

#include <algorithm>

#include "narrate/tracker/reference.hpp"

namespace narrate::tracker::testing {

inline ReferencePlan line_plan(double t, const Vec3& from, double yaw_from, const Vec3& to,
                               double yaw_to, double speed) {
  ReferencePlan p;
  p.t0 = t;
  p.dt = 0.05;
  Vec3 x = from;
  double yaw = yaw_from;
  for (int k = 0; k <= 15; ++k) {
    p.positions.push_back(x);
    p.yaws.push_back(yaw);
    const Vec3 d = to - x;
    const double step = speed * p.dt;
    x = d.norm() <= step ? to : Vec3(x + d.normalized() * step);
    yaw += std::clamp(yaw_to - yaw, -0.5 * p.dt, 0.5 * p.dt);
  }
  return p;
}

}  // namespace narrate::tracker::testing
