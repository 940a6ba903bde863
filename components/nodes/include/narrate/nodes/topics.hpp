#pragma once
// The topics of a run (DESIGN §3, ROS 2 habits): their names, IDL types, how they travel and who
// writes them. The participants use the names; `narrate topic` uses the table.

#include <string>
#include <vector>

#include "narrate/dds/topic_kind.hpp"

namespace narrate::nodes {

namespace topic {
constexpr const char* kRobotDescription = "/robot_description";  // the cell's URDF, latched
constexpr const char* kCell = "/robot/cell";     // the cell's structured description, latched
constexpr const char* kStates = "/robot/state";  // every tick, for the tracker
constexpr const char* kStatesMpc = "/robot/state/mpc_tick";  // MPC ticks, for the planning side
constexpr const char* kScene = "/scene/ground_truth";
constexpr const char* kEstimated = "/scene/estimated";   // perception's estimate, MPC ticks
constexpr const char* kMarkers = "/perception/markers";  // the markers of a frame tick
constexpr const char* kPoints = "/perception/points";    // the clustered depth points, world
constexpr const char* kPerceptionStatus = "/perception/status";  // its figures, MPC ticks
constexpr const char* kPerceptionCell = "/perception/cell";  // what perception looks for, latched
constexpr const char* kClock = "/clock";
constexpr const char* kDecision = "/episode/decision";
constexpr const char* kStatus = "/episode/status";    // the language participant's progress
constexpr const char* kVerdict = "/episode/verdict";  // the simulator's end of the episode
constexpr const char* kReady = "/episode/ready";      // a participant's readers and writers matched
constexpr const char* kTrajectory = "/mpc/trajectory";
constexpr const char* kCommand = "/tracker/command";
constexpr const char* kFeedback = "/language/feedback";
constexpr const char* kPlan = "/language/plan";
constexpr const char* kFormulation = "/language/formulation";
constexpr const char* kInstruction = "/language/instruction";
// For ROS 2 viewers (RViz, Foxglove), under the names robot_state_publisher and tf2 use.
constexpr const char* kJointStates = "/joint_states";    // the arms' joints by URDF name, 100 Hz
constexpr const char* kTf = "/tf";                       // link and object frames
constexpr const char* kTfStatic = "/tf_static";          // arm bases, camera optical frames
constexpr const char* kSceneMarkers = "/scene/markers";  // objects, plans, keep-out spheres
}  // namespace topic

/// The types of the topics by their ROS 2 names (as `ros2 topic list -t` and bags name them);
/// dds::dds_type_name() gives the name they have on the wire.
namespace type {
constexpr const char* kString = "std_msgs/msg/String";
constexpr const char* kCell = "narrate_msgs/msg/CellDescription";
constexpr const char* kImage = "sensor_msgs/msg/Image";
constexpr const char* kCameraInfo = "sensor_msgs/msg/CameraInfo";
constexpr const char* kPointCloud2 = "sensor_msgs/msg/PointCloud2";
constexpr const char* kMarkers = "narrate_msgs/msg/MarkerDetections";
constexpr const char* kSceneSample = "narrate_msgs/msg/SceneSample";
constexpr const char* kJointState = "sensor_msgs/msg/JointState";
constexpr const char* kTf = "tf2_msgs/msg/TFMessage";
constexpr const char* kMarkerArray = "visualization_msgs/msg/MarkerArray";
}  // namespace type

/// One topic of a run.
struct TopicSpec {
  std::string name;
  std::string type;  ///< its ROS 2 type ("narrate_msgs/msg/Plan")
  dds::TopicKind kind;
  std::string writers;  ///< the participants that write it
  std::string about;    ///< what a sample is
};

/// Every topic of a run, in pipeline order.
const std::vector<TopicSpec>& run_topics();

/// The run topic called `name`, or nullptr.
const TopicSpec* find_topic(const std::string& name);

}  // namespace narrate::nodes
