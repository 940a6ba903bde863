# Joint torques and gripper commands for one physics tick; topic /tracker/command (best effort,
# keep last 64: a lost one is asked for again; plain, like RobotStates). In lockstep the simulator steps when the command of its
# tick has arrived.
uint64 tick
uint32 arm_count
uint32[2] joint_count
float64[32] torques  # N m, arm a's joint j at [16 a + j]
bool[2] gripper_set  # a new gripper command this tick
float64[2] gripper_width  # m
float64[2] gripper_force  # N
bool finished  # the executive's plan is done (the episode settles, then ends)
float64 tracking_sq  # tracking figures so far (sum of squares, m^2)
uint32 tracking_samples
float64 tracking_max
char[256] fault  # non-empty (NUL-terminated): a participant vanished, arms hold
