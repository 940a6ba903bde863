# The markers of every camera's frame of one frame tick; topic /perception/markers.
std_msgs/Header header
uint64 tick
MarkerDetection[] markers
