#pragma once
// The cell description <-> its IDL sample (/robot/cell), exactly: the planning, MPC and tracking
// participants build from the sample the same arms the in-process run builds from the value.

#include <narrate_msgs/Cell.h>

#include "narrate/episode/cell.hpp"

namespace narrate::nodes {

/// Throws InputError when the cell exceeds the IDL's bounds (arms, joints, fingers).
narrate_msgs::msg::CellDescription to_msg(const episode::CellDescription& cell);
episode::CellDescription from_msg(const narrate_msgs::msg::CellDescription& m);

}  // namespace narrate::nodes
