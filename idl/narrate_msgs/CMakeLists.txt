# The ROS 2 package of NARRATE's own message types, for a ROS 2 workspace (colcon build): with it
# installed, ros2 topic echo and ros2 bag decode a run's topics. NARRATE itself does not build
# this file; its types come from the .idl files one level up, which define the same fields in the
# same order (tests/idl/test_msg_files.cpp).
cmake_minimum_required(VERSION 3.8)
project(narrate_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ArmDecision.msg"
  "msg/ArmDescription.msg"
  "msg/ArmTrajectory.msg"
  "msg/BoxDescription.msg"
  "msg/BoxShape.msg"
  "msg/CellDescription.msg"
  "msg/Clock.msg"
  "msg/Decision.msg"
  "msg/EpisodeStatus.msg"
  "msg/Formulation.msg"
  "msg/JointCommands.msg"
  "msg/JointDescription.msg"
  "msg/MarkerDetection.msg"
  "msg/MarkerDetections.msg"
  "msg/ObjectGeometry.msg"
  "msg/ObjectState.msg"
  "msg/ObservedArm.msg"
  "msg/Plan.msg"
  "msg/RobotState.msg"
  "msg/RobotStates.msg"
  "msg/SceneSample.msg"
  "msg/SceneState.msg"
  "msg/Trajectory.msg"
  "msg/UserMessage.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
