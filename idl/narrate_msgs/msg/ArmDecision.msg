# One arm's part of a decision.
string arm
bool hold
string reason
bool gripper_set  # a gripper command from now on
float64 gripper_width  # m
float64 gripper_force  # N
