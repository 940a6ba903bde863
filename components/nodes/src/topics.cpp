#include "narrate/nodes/topics.hpp"

#include "narrate/runner/perception_options.hpp"
#include "sensor_convert.hpp"

namespace narrate::nodes {

namespace {

// The pipeline's topics and, after the scene, those of the cameras (the simulated cells'
// two) and of perception.
std::vector<TopicSpec> all_topics() {
  using dds::TopicKind;
  using namespace topic;
  std::vector<TopicSpec> all = {
      {kRobotDescription, type::kString, TopicKind::Latched, "sim",
       "the cell's URDF: every arm under a world link (robot_state_publisher's topic)"},
      {kCell, type::kCell, TopicKind::Latched, "sim",
       "the cell: per arm its URDF, base pose, tool link, joints, limits, gripper; the period"},
      {kClock, "narrate_msgs/msg/Clock", TopicKind::Sampled, "sim", "sim time at MPC ticks"},
      {kStates, "narrate_msgs/msg/RobotStates", TopicKind::Stream, "sim",
       "joint states and gripper widths, every tick"},
      {kStatesMpc, "narrate_msgs/msg/RobotStates", TopicKind::Lockstep, "sim",
       "the same, at MPC ticks"},
      {kJointStates, type::kJointState, TopicKind::Sampled, "sim",
       "the arms' joint positions by their /robot_description names (a finger at half the "
       "opening), every 10th tick (100 Hz of sim time)"},
      {kTf, type::kTf, TopicKind::Latched, "sim, perception",
       "every link in its parent link every 10th tick; the objects (by name) and perception's "
       "estimates (estimated/NAME) in the world at MPC ticks"},
      {kTfStatic, type::kTf, TopicKind::Latched, "sim, camera NAME",
       "world -> each arm's base link; world -> a camera's optical frame (its calibration)"},
      {kScene, type::kSceneSample, TopicKind::Lockstep, "sim",
       "object poses and sizes at MPC ticks"},
      {kPerceptionCell, type::kString, TopicKind::Latched, "sim",
       "what perception looks for: marker map, object models, fixtures, objects (JSON)"},
  };
  for (const std::string& c : runner::PerceptionOptions{}.cameras) {
    const CameraTopics t = camera_topics(c);
    const std::string by = "camera " + c;
    all.push_back({t.color, type::kImage, TopicKind::Frames, by, "colour image, rgb8"});
    all.push_back({t.depth, type::kImage, TopicKind::Frames, by,
                   "depth aligned to the colour image, 16UC1 mm"});
    all.push_back(
        {t.info, type::kCameraInfo, TopicKind::Frames, by, "the colour camera's intrinsics"});
    all.push_back({t.calibration, type::kString, TopicKind::Latched, by,
                   "its calibration: intrinsics and optical frame in the world (YAML)"});
  }
  const std::vector<TopicSpec> rest = {
      {kEstimated, type::kSceneSample, TopicKind::Lockstep, "perception",
       "the scene estimate (stamps, cameras, confidence, held, stale) at MPC ticks"},
      {kMarkers, type::kMarkers, TopicKind::Frames, "perception",
       "the markers found at a frame tick, poses in the optical frame"},
      {kPoints, type::kPointCloud2, TopicKind::Frames, "perception",
       "the clustered depth points of a frame tick, world"},
      {kPerceptionStatus, "narrate_msgs/msg/EpisodeStatus", TopicKind::Events, "perception",
       "perception's figures so far (frames, latency, calibration) at MPC ticks, for the verdict"},
      {kInstruction, "narrate_msgs/msg/UserMessage", TopicKind::Latched, "language",
       "the instruction the plan was made for"},
      {kFeedback, "narrate_msgs/msg/UserMessage", TopicKind::Events, "a person",
       "feedback to the Task Planner or the Optimization Designer"},
      {kPlan, "narrate_msgs/msg/Plan", TopicKind::Latched, "language", "the current plan"},
      {kFormulation, "narrate_msgs/msg/Formulation", TopicKind::Lockstep, "language",
       "a new formulation (the OD answer, for the MPC to compile) from its MPC tick on"},
      {kDecision, "narrate_msgs/msg/Decision", TopicKind::Lockstep, "language",
       "the executive's decision at an MPC tick"},
      {kStatus, "narrate_msgs/msg/EpisodeStatus", TopicKind::Events, "language",
       "progress, plan and MPC statistics at MPC ticks"},
      {kTrajectory, "narrate_msgs/msg/Trajectory", TopicKind::Lockstep, "mpc",
       "the MPC's solution at an MPC tick"},
      {kSceneMarkers, type::kMarkerArray, TopicKind::Latched, "language, mpc",
       "at MPC ticks: the objects and their names (language); each arm's plan, gripper points "
       "and the formulation's keep-out spheres (mpc)"},
      {kCommand, "narrate_msgs/msg/JointCommands", TopicKind::Stream, "tracker",
       "joint torques and gripper commands, every tick"},
      {kReady, "narrate_msgs/msg/EpisodeStatus", TopicKind::Events, "language, mpc, tracker",
       "a participant's readers and writers matched"},
      {kVerdict, "narrate_msgs/msg/EpisodeStatus", TopicKind::Events, "sim",
       "the end of the episode and its verdict"},
  };
  all.insert(all.end(), rest.begin(), rest.end());
  return all;
}

}  // namespace

const std::vector<TopicSpec>& run_topics() {
  static const std::vector<TopicSpec> all = all_topics();
  return all;
}

const TopicSpec* find_topic(const std::string& name) {
  for (const TopicSpec& t : run_topics())
    if (t.name == name) return &t;
  return nullptr;
}

}  // namespace narrate::nodes
