#pragma once
// Episode values <-> IDL samples. Every conversion is exact (doubles travel as doubles), so a
// multi-process run computes what the in-process run computes.

#include <narrate_msgs/Episode.h>
#include <narrate_msgs/Formulation.h>
#include <narrate_msgs/Trajectory.h>

#include <vector>

#include "narrate/episode/stages.hpp"

namespace narrate::nodes {

geometry_msgs::msg::Vector3 to_msg(const Vec3& v);
Vec3 from_msg(const geometry_msgs::msg::Vector3& v);
/// A position (geometry_msgs/Point: a pose's; Vector3 is for directions and rates).
geometry_msgs::msg::Point point_msg(const Vec3& v);
Vec3 from_msg(const geometry_msgs::msg::Point& p);

/// Joint states of every arm at one tick.
narrate_msgs::msg::RobotStates to_msg(unsigned long long tick, double t,
                                      const std::vector<std::string>& arms,
                                      const std::vector<episode::ArmInput>& in);
/// Throws InputError for a sample that does not fit the arms (count, sizes, non-finite).
std::vector<episode::ArmInput> from_msg(const narrate_msgs::msg::RobotStates& s,
                                        const std::vector<std::string>& arms,
                                        const std::vector<int>& dofs);

/// The objects of an MPC tick; `estimated`: perception's estimate (SOURCE_ESTIMATED).
narrate_msgs::msg::SceneSample to_msg(unsigned long long tick,
                                      const std::vector<ObjectState>& objects,
                                      bool estimated = false);
std::vector<ObjectState> from_msg(const narrate_msgs::msg::SceneSample& s);

/// The decision with the scene it was made on; a new formulation travels apart (below).
narrate_msgs::msg::Decision to_msg(unsigned long long tick, double t, const episode::Decision& d,
                                   const SceneState& scene);
/// The decision without its formulation (the trackers need none; the MPC adds it from the
/// tick's /language/formulation sample).
episode::Decision decision_from_msg(const narrate_msgs::msg::Decision& m);
SceneState scene_from_msg(const narrate_msgs::msg::Decision& m);

/// A new formulation as /language/formulation carries it to the MPC participant: the answer's
/// three fields as written, uncompiled.
narrate_msgs::msg::Formulation to_msg(unsigned long long tick, double t,
                                      const episode::FormulationChange& f,
                                      const std::vector<std::string>& arms);
/// The formulation for the MPC participant to compile. Throws InputError when it does not fit
/// the arms.
episode::FormulationChange formulation_from_msg(const narrate_msgs::msg::Formulation& m,
                                                const std::vector<std::string>& arms);

narrate_msgs::msg::Trajectory to_msg(unsigned long long tick, int formulation_id, double dt,
                                     const std::vector<std::string>& arms,
                                     const mpc::MpcSolution& s);
mpc::MpcSolution from_msg(const narrate_msgs::msg::Trajectory& m);

narrate_msgs::msg::JointCommands to_msg(unsigned long long tick,
                                        const std::vector<std::string>& arms,
                                        const std::vector<episode::ArmOutput>& out);
/// Throws InputError for torques that do not fit or are not finite (never applied).
std::vector<episode::ArmOutput> from_msg(const narrate_msgs::msg::JointCommands& m,
                                         const std::vector<int>& dofs);
/// The fault text of a command ("" when none).
std::string fault_of(const narrate_msgs::msg::JointCommands& m);
void set_fault(narrate_msgs::msg::JointCommands& m, const std::string& fault);

}  // namespace narrate::nodes
