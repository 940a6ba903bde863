#pragma once
// The shipped Panda as the tracker's tests model it: its URDF, the chain from panda_link0 to
// the tool centre point, and its "ready" posture. NARRATE_SOURCE_DIR locates the URDF.

#include <Eigen/Core>
#include <string>

#include "narrate/tracker/robot_model.hpp"

namespace narrate::testing {

inline const std::string kPandaUrdf = std::string(NARRATE_SOURCE_DIR) + "/sim/robots/panda.urdf";

/// The arm chain: panda_link0 to panda_hand_tcp.
inline tracker::ChainSpec panda_chain() {
  tracker::ChainSpec s;
  s.base_link = "panda_link0";
  s.tip_link = "panda_hand_tcp";
  return s;
}

inline tracker::RobotModel panda_model() {
  return tracker::RobotModel::from_urdf_file(kPandaUrdf, panda_chain());
}

/// The "ready" posture, rad (the gripper pointing down).
inline Eigen::VectorXd panda_ready() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  return q;
}

}  // namespace narrate::testing
