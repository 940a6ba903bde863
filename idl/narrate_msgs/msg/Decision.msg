# The executive's decision at one MPC tick; topic /episode/decision (reliable, keep last), read
# by the MPC and the tracker participants. It carries the scene it decided on, which the MPC
# plans from and the trackers start from. A new formulation's answer travels apart, on
# /language/formulation, to the MPC participant alone (the trackers never need it).
std_msgs/Header header
uint64 tick
float64 t
bool formulation_set  # a new formulation from this tick on (/language/formulation)
uint32 new_formulation_id
bool solve
uint32 formulation_id  # the formulation this tick's solve uses
ArmDecision[<=4] arms
bool finished  # the plan is done or failed
ObservedArm[<=4] observed
ObjectState[<=64] objects
