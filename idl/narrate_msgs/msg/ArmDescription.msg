# One arm of the cell.
string name  # "" for the single arm of a cell, "left" / "right" for two
string model  # which robot ("panda", "ur5e")
string urdf  # the arm's own URDF text, with its own link and joint names
string base_link  # the chain's first link
string tool_link  # the tool centre point the arm is commanded at
geometry_msgs/Pose base  # the base link in the world
JointDescription[<=16] joints  # controlled joints, base to tool
float64[<=16] home_positions  # rest posture, rad (m)
string[<=4] finger_joints  # a parallel gripper's prismatic joints
float64 gripper_max_width  # m, fully open
float64 max_grasp_force  # N per finger
float64 finger_speed  # m/s per finger
BoxDescription hand  # the hand's box in the tool frame
