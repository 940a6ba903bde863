# All objects at one instant; topics /scene/ground_truth and /scene/estimated.
# SceneSource
uint32 SOURCE_GROUND_TRUTH=0
uint32 SOURCE_ESTIMATED=1

std_msgs/Header header
uint32 source  # a SceneSource: SOURCE_GROUND_TRUTH, SOURCE_ESTIMATED
ObjectState[<=64] objects
