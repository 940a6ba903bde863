# Every arm's measured state at one physics tick; topic /robot/state (best effort, keep last 64:
# the simulator writes a state again when its answer is late), and /robot/state/mpc_tick at MPC
# ticks (reliable, transient local).
# One sample carries all arms, so the participants see one consistent instant per tick. A plain
# type (fixed arrays, no strings): Fast DDS hands it between processes on this host through
# shared memory without serializing it (data sharing), which is what keeps a 1 kHz lockstep
# exchange cheap. Arms are in the task's order ("" alone, or "left" then "right"); the joint
# arrays hold arm a's joint j at [16 a + j] (one dimension, as ROS 2 messages have).
uint64 tick
float64 t  # sim seconds
uint32 arm_count  # 1 or 2
uint32[2] joint_count  # per arm
float64[32] joint_positions  # rad, in the URDF's joint order
float64[32] joint_velocities  # rad/s
float64[2] gripper_width  # m
