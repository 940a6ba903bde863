# Joints by name: positions (rad, m), velocities (rad/s, m/s), efforts (N m, N); a list may be
# empty when not measured.
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
