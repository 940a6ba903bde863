#pragma once
// ROS 2's names on the wire, as rmw_fastrtps gives them, so that ROS 2 tools see our topics and
// types: a topic "/robot/state" travels as "rt/robot/state", a type "sensor_msgs/msg/Image" as
// "sensor_msgs::msg::dds_::Image_" (fastddsgen -typeros2 registers our types so).

#include <string>

namespace narrate::dds {

/// The name a ROS 2 type has on the wire: "sensor_msgs/msg/Image" ->
/// "sensor_msgs::msg::dds_::Image_". Throws std::invalid_argument for a name that is not
/// pkg/msg/Type.
std::string dds_type_name(const std::string& ros_type);

/// The ROS 2 name of a wire type, or "" for one that is not ROS 2's:
/// "sensor_msgs::msg::dds_::Image_" -> "sensor_msgs/msg/Image".
std::string ros_type_name(const std::string& dds_type);

/// The DDS topic name of ROS 2 topic `name`: "/robot/state" -> "rt/robot/state".
std::string dds_topic_name(const std::string& name);

/// The ROS 2 name of a DDS topic, or "" for one that is not a ROS 2 topic ("rt/x" -> "/x").
std::string ros_topic_name(const std::string& dds_name);

}  // namespace narrate::dds
