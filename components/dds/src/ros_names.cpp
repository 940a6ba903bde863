#include "narrate/dds/ros_names.hpp"

#include <stdexcept>

namespace narrate::dds {

std::string dds_type_name(const std::string& ros_type) {
  const auto first = ros_type.find('/'), last = ros_type.rfind('/');
  if (first == std::string::npos || first == last)
    throw std::invalid_argument("\"" + ros_type + "\" is not a ROS 2 type name (pkg/msg/Type)");
  return ros_type.substr(0, first) + "::" + ros_type.substr(first + 1, last - first - 1) +
         "::dds_::" + ros_type.substr(last + 1) + "_";
}

std::string ros_type_name(const std::string& dds_type) {
  const std::string mark = "::dds_::";
  const auto at = dds_type.find(mark), first = dds_type.find("::");
  if (at == std::string::npos || first == std::string::npos || first >= at ||
      dds_type.size() <= at + mark.size() + 1 || dds_type.back() != '_')
    return "";
  return dds_type.substr(0, first) + "/" + dds_type.substr(first + 2, at - first - 2) + "/" +
         dds_type.substr(at + mark.size(), dds_type.size() - at - mark.size() - 1);
}

namespace {
// rmw_fastrtps's prefix of topics (services and actions have others, which runs do not use).
constexpr const char* kTopicPrefix = "rt";
}  // namespace

std::string dds_topic_name(const std::string& name) {
  if (name.empty() || name[0] != '/')
    throw std::invalid_argument("topic \"" + name + "\" is not an absolute ROS 2 name (/a/b)");
  return kTopicPrefix + name;
}

std::string ros_topic_name(const std::string& dds_name) {
  const std::string prefix = std::string(kTopicPrefix) + "/";
  return dds_name.rfind(prefix, 0) == 0 ? dds_name.substr(prefix.size() - 1) : std::string();
}

}  // namespace narrate::dds
