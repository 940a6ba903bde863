#pragma once
// The run topics' IDL types as JSON (narrate topic echo): every field, by its IDL name; fixed
// arrays cut to their counts; times in seconds.

#include <narrate_msgs/CellPubSubTypes.h>
#include <narrate_msgs/EpisodePubSubTypes.h>
#include <narrate_msgs/FormulationPubSubTypes.h>
#include <narrate_msgs/PerceptionPubSubTypes.h>
#include <narrate_msgs/SensorPubSubTypes.h>
#include <narrate_msgs/StandardPubSubTypes.h>
#include <narrate_msgs/TrajectoryPubSubTypes.h>
#include <narrate_msgs/VisualizationPubSubTypes.h>

#include <nlohmann/json.hpp>

namespace narrate::introspect {

nlohmann::json to_json(const std_msgs::msg::String& m);
/// Each arm's URDF as its byte count: /robot_description prints the whole text.
nlohmann::json to_json(const narrate_msgs::msg::CellDescription& m);
nlohmann::json to_json(const narrate_msgs::msg::Clock& m);
nlohmann::json to_json(const narrate_msgs::msg::RobotStates& m);
nlohmann::json to_json(const narrate_msgs::msg::JointCommands& m);
nlohmann::json to_json(const narrate_msgs::msg::SceneSample& m);
nlohmann::json to_json(const narrate_msgs::msg::Decision& m);
nlohmann::json to_json(const narrate_msgs::msg::Trajectory& m);
nlohmann::json to_json(const narrate_msgs::msg::EpisodeStatus& m);
nlohmann::json to_json(const narrate_msgs::msg::UserMessage& m);
nlohmann::json to_json(const narrate_msgs::msg::Plan& m);
nlohmann::json to_json(const narrate_msgs::msg::Formulation& m);
nlohmann::json to_json(const sensor_msgs::msg::Image& m);  ///< data as its byte count
nlohmann::json to_json(const sensor_msgs::msg::CameraInfo& m);
nlohmann::json to_json(const sensor_msgs::msg::PointCloud2& m);  ///< data as its byte count
nlohmann::json to_json(const narrate_msgs::msg::MarkerDetections& m);
nlohmann::json to_json(const sensor_msgs::msg::JointState& m);
nlohmann::json to_json(const tf2_msgs::msg::TFMessage& m);
/// A marker's texture and mesh file as their byte counts.
nlohmann::json to_json(const visualization_msgs::msg::MarkerArray& m);

}  // namespace narrate::introspect
