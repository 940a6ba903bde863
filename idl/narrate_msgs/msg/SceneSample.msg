# The objects at one MPC tick (ground truth from the simulator, or perception's estimate);
# topic /scene/ground_truth (reliable, keep last).
# SceneSource
uint32 SOURCE_GROUND_TRUTH=0
uint32 SOURCE_ESTIMATED=1

std_msgs/Header header
uint64 tick
uint32 source  # a SceneSource: SOURCE_GROUND_TRUTH, SOURCE_ESTIMATED
ObjectState[<=64] objects
