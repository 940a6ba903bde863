#pragma once
// What every participant derives from the cell description and the run's options, and the
// typed readers and writers of the run's topics.

#include <narrate_msgs/EpisodePubSubTypes.h>
#include <narrate_msgs/FormulationPubSubTypes.h>
#include <narrate_msgs/TrajectoryPubSubTypes.h>

#include <string>
#include <vector>

#include "narrate/dds/bus.hpp"
#include "narrate/episode/cell.hpp"
#include "narrate/episode/stages.hpp"
#include "narrate/nodes/nodes.hpp"

namespace narrate::nodes {

using StatesReader =
    dds::Reader<narrate_msgs::msg::RobotStates, narrate_msgs::msg::RobotStatesPubSubType>;
using ScenesReader =
    dds::Reader<narrate_msgs::msg::SceneSample, narrate_msgs::msg::SceneSamplePubSubType>;
using DecisionReader =
    dds::Reader<narrate_msgs::msg::Decision, narrate_msgs::msg::DecisionPubSubType>;
using FormulationReader =
    dds::Reader<narrate_msgs::msg::Formulation, narrate_msgs::msg::FormulationPubSubType>;
using TrajectoryReader =
    dds::Reader<narrate_msgs::msg::Trajectory, narrate_msgs::msg::TrajectoryPubSubType>;
using StatusReader =
    dds::Reader<narrate_msgs::msg::EpisodeStatus, narrate_msgs::msg::EpisodeStatusPubSubType>;
using FeedbackReader =
    dds::Reader<narrate_msgs::msg::UserMessage, narrate_msgs::msg::UserMessagePubSubType>;
using StatesWriter =
    dds::Writer<narrate_msgs::msg::RobotStates, narrate_msgs::msg::RobotStatesPubSubType>;
using StatusWriter =
    dds::Writer<narrate_msgs::msg::EpisodeStatus, narrate_msgs::msg::EpisodeStatusPubSubType>;

/// The episode's arms and timing, as every participant builds them from the cell description.
struct Setup {
  episode::CellDescription cell;  ///< as the robot side described it
  std::vector<episode::ArmSetup> arms;
  std::vector<std::string> names;  ///< the arms as the dialect names them
  std::vector<int> dofs;
  double tick = 0.001;   ///< physics tick, s
  bool lockstep = true;  ///< the robot waits for every command (else it runs on its own clock)
  int every = 50;        ///< physics ticks per MPC tick
  mpc::MpcOptions mpc;
};

/// The arms' models from the cell description, the control period as the physics tick, and the
/// MPC's options of a run (lockstep: the MPC is never bound by the wall clock). Throws
/// InputError naming what is wrong with the description.
Setup setup_of(const episode::CellDescription& cell, const runner::RunOptions& o);

/// The bus of participant `name` ("sim", "language", ...).
dds::BusOptions bus_options(const NodeOptions& n, const std::string& name);

}  // namespace narrate::nodes
