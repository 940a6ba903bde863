# Frame child_frame_id in frame header.frame_id at header.stamp.
std_msgs/Header header
string child_frame_id
Transform transform
