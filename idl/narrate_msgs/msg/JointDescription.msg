# One controlled joint, with its limits as the arm's URDF states them.
string name
float64 lower  # rad (m for prismatic); -1e9 for a continuous joint
float64 upper  # rad (m); 1e9 for a continuous joint
float64 velocity  # rad/s (m/s)
float64 effort  # N m (N)
