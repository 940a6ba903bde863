#pragma once
// The cell description on the bus: the robot side latches it on /robot/cell and, as one URDF,
// on /robot_description (as ROS 2's robot_state_publisher does); the planning, MPC, tracking
// and perception participants wait for it and build their arms from it.

#include <narrate_msgs/CellPubSubTypes.h>
#include <narrate_msgs/StandardPubSubTypes.h>

#include <functional>
#include <string>

#include "narrate/dds/bus.hpp"
#include "narrate/episode/cell.hpp"
#include "setup.hpp"

namespace narrate::nodes {

/// The cell's URDF for /robot_description: every arm under a `world` link, a two-arm cell's
/// names prefixed with the arm's ("left_panda_link0").
std::string cell_urdf(const episode::CellDescription& cell);

/// The robot side's latched writers of its description; they live as long as the run, so a
/// participant that joins late still gets it.
class CellPublisher {
 public:
  CellPublisher(dds::Bus& bus, const episode::CellDescription& cell);
  CellPublisher(const CellPublisher&) = delete;
  CellPublisher& operator=(const CellPublisher&) = delete;

 private:
  dds::Writer<narrate_msgs::msg::CellDescription, narrate_msgs::msg::CellDescriptionPubSubType>
      cell_;
  dds::Writer<std_msgs::msg::String, std_msgs::msg::StringPubSubType> urdf_;
};

/// A latched text sample (std_msgs/String), written once and kept for the run, so a participant
/// that joins late still gets it: /perception/cell, a camera's calibration.
class LatchedText {
 public:
  LatchedText(dds::Bus& bus, const std::string& topic, const std::string& text);
  LatchedText(const LatchedText&) = delete;
  LatchedText& operator=(const LatchedText&) = delete;

 private:
  dds::Writer<std_msgs::msg::String, std_msgs::msg::StringPubSubType> writer_;
};

/// Waits for the latched text on `topic` (`what` it is and its `writer`, for messages) and hands
/// it to `take`. A text `take` refuses (InputError) is logged with what is wrong and the next one
/// is awaited. Throws InputError with the last fault when none usable came within `timeout_s`,
/// dds::PeerLost when none came at all or a stop was requested.
void await_text(dds::Bus& bus, const std::string& topic, const std::string& what,
                const std::string& writer, double timeout_s, const std::string& who,
                const std::function<void(const std::string&)>& take);

/// Waits for the cell description on /robot/cell and builds the run's setup from it. A
/// description that cannot be used is logged with what is wrong and where, and the next one is
/// awaited (nothing is commanded meanwhile, so the arms hold). Throws InputError with the last
/// fault when none usable came within `timeout_s`, dds::PeerLost when none came at all or a stop
/// was requested. `who` names the participant in its log.
Setup await_setup(dds::Bus& bus, const runner::RunOptions& o, double timeout_s,
                  const std::string& who);

}  // namespace narrate::nodes
