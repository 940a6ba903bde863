#pragma once
// The ROS 2 .msg definitions of every type a run's topics carry (idl/narrate_msgs/msg for ours,
// idl/ros2 for the standard ones), as bags and the live view hand them to other tools: the
// `ros2msg` schema of a type is its .msg text followed by that of each type it uses.
// No Fast DDS here: plain text.

#include <string>
#include <vector>

namespace narrate::msgs {

/// The .msg text of ROS 2 type `type` ("sensor_msgs/msg/Image"), or nullptr for a type idl/
/// has no .msg file of.
const std::string* definition(const std::string& type);

/// Every type with a .msg file, sorted.
std::vector<std::string> defined_types();

/// One field of a .msg definition.
struct MsgField {
  std::string type;   ///< as written, its array suffix removed: "float64", "geometry_msgs/Point"
  std::string array;  ///< "" (one value), "[]", "[<=16]" or "[32]"
  std::string name;
};

/// The fields of a .msg text in order (constants and comments left out). Throws
/// std::invalid_argument naming the line for one that is neither.
std::vector<MsgField> parse_fields(const std::string& text);

/// The full name of a field's type as used in package `package` ("Point" in geometry_msgs ->
/// "geometry_msgs/msg/Point"); "" for a primitive type.
std::string resolve_type(const std::string& field_type, const std::string& package);

/// The `ros2msg` schema of `type`, as rosbag2 writes one: its .msg text, then for every type it
/// uses (recursively, each once) a line of 80 '=', "MSG: pkg/Type" and that type's text.
/// Throws std::invalid_argument naming the type (and who uses it) when a .msg file is missing.
std::string ros2msg_schema(const std::string& type);

}  // namespace narrate::msgs
