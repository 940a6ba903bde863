# The arm as the executive observed it (forward kinematics of the joint state).
string arm
geometry_msgs/Vector3 position
float64 psi
geometry_msgs/Vector3 velocity
float64 gripper_width
