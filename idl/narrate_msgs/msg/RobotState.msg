# Measured state of one arm ("" single arm, "left", "right"); topic /robot/<arm>/state.
# GraspState
uint32 GRASP_UNKNOWN=0
uint32 GRASP_EMPTY=1
uint32 GRASP_HOLDING=2

std_msgs/Header header
string arm
float64[<=16] joint_positions  # rad (prismatic: m)
float64[<=16] joint_velocities  # rad/s
float64[<=16] joint_torques  # measured, N m
geometry_msgs/Pose ee_pose  # tool centre point between the finger tips
geometry_msgs/Vector3 ee_linear_velocity  # m/s
float64 ee_yaw  # psi, rad, about world z
float64 gripper_width  # m, 0 .. 0.08 for the Panda hand
uint32 grasp  # a GraspState: GRASP_UNKNOWN, GRASP_EMPTY, GRASP_HOLDING
