# An Optimization Designer answer for one sub-task, from the MPC tick on at which the executive
# applies it; topic /language/formulation (reliable, transient local, keep last 64: every one
# reaches the MPC participant, which compiles it, the one compiler over DDS; an observer that
# joins late gets the current one). The three fields travel as the designer wrote them: nothing
# is turned into text and parsed again on the way.
std_msgs/Header header
uint64 tick  # the MPC tick from which it applies (its Decision's)
uint32 formulation_id  # increases with every new formulation of an episode
string task_text  # the sub-task the formulation is for
string objective
string[<=64] equality_constraints
string[<=64] inequality_constraints
string[<=2] arms  # "" for one arm, or "left" and "right"
geometry_msgs/Vector3[<=2] x0  # per arm, where it was when the formulation was applied
