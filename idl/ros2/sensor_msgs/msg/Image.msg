# An uncompressed image: `height` rows of `step` bytes (rgb8; 16UC1 depth in millimetres).
std_msgs/Header header
uint32 height
uint32 width
string encoding
uint8 is_bigendian
uint32 step
uint8[] data
