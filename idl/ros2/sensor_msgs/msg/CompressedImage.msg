# An encoded image ("png", "jpeg"), as its file's bytes.
std_msgs/Header header
string format
uint8[] data
