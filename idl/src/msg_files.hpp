#pragma once
// The .msg files of idl/, embedded by the build (embed_msgs.cmake).

#include <string>
#include <vector>

namespace narrate::msgs {

/// One .msg file: its ROS 2 type ("sensor_msgs/msg/Image") and its text.
struct MsgFile {
  const char* type;
  const char* text;
};

/// Every .msg file of idl/narrate_msgs and idl/ros2, by type name.
const std::vector<MsgFile>& msg_files();

}  // namespace narrate::msgs
