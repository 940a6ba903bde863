#include "narrate/nodes/topics.hpp"

namespace narrate::nodes {

const std::vector<TopicSpec>& run_topics() {
  using dds::TopicKind;
  using namespace topic;
  static const std::vector<TopicSpec> all = {
      {kClock, "narrate::msg::Clock", TopicKind::Sampled, "sim", "sim time at MPC ticks"},
      {kStates, "narrate::msg::RobotStates", TopicKind::Stream, "sim",
       "joint states and gripper widths, every tick"},
      {kStatesMpc, "narrate::msg::RobotStates", TopicKind::Lockstep, "sim",
       "the same, at MPC ticks"},
      {kScene, "narrate::msg::SceneSample", TopicKind::Lockstep, "sim",
       "object poses and sizes at MPC ticks"},
      {kInstruction, "narrate::msg::UserMessage", TopicKind::Latched, "language",
       "the instruction the plan was made for"},
      {kFeedback, "narrate::msg::UserMessage", TopicKind::Events, "a person",
       "feedback to the Task Planner or the Optimization Designer"},
      {kPlan, "narrate::msg::Plan", TopicKind::Latched, "language", "the current plan"},
      {kFormulation, "narrate::msg::Formulation", TopicKind::Lockstep, "language",
       "a new formulation (the OD answer, for the MPC to compile) from its MPC tick on"},
      {kDecision, "narrate::msg::Decision", TopicKind::Lockstep, "language",
       "the executive's decision at an MPC tick"},
      {kStatus, "narrate::msg::EpisodeStatus", TopicKind::Events, "language",
       "progress, plan and MPC statistics at MPC ticks"},
      {kTrajectory, "narrate::msg::Trajectory", TopicKind::Lockstep, "mpc",
       "the MPC's solution at an MPC tick"},
      {kCommand, "narrate::msg::JointCommands", TopicKind::Stream, "tracker",
       "joint torques and gripper commands, every tick"},
      {kReady, "narrate::msg::EpisodeStatus", TopicKind::Events, "language, mpc, tracker",
       "a participant's readers and writers matched"},
      {kVerdict, "narrate::msg::EpisodeStatus", TopicKind::Events, "sim",
       "the end of the episode and its verdict"},
  };
  return all;
}

const TopicSpec* find_topic(const std::string& name) {
  for (const TopicSpec& t : run_topics())
    if (t.name == name) return &t;
  return nullptr;
}

}  // namespace narrate::nodes
