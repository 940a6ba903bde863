# One object of the scene, as the Optimization Designer sees it (name.position, .size, .psi).
string name
geometry_msgs/Vector3 position
geometry_msgs/Quaternion orientation
float64 size  # characteristic size, m (cube edge)
float64 yaw  # psi, rad, about world z
geometry_msgs/Vector3 linear_velocity
string parent  # the object this is a frame of ("pan" for "pan_handle"), else ""
ObjectGeometry geometry
# An estimate's provenance (ground truth: stamp_s < 0, confidence 1, no cameras). The stamp
# is sim seconds as a double, not a Time, so every composition compares the same value.
float64 stamp_s  # sim time of its newest observation, s
float64 confidence  # 0 .. 1
string[<=8] cameras  # the cameras whose views it comes from
bool held  # carried by a hand: follows the hand between observations
bool stale  # not observed for longer than perception trusts an estimate
