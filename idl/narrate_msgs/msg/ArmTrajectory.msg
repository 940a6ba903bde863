# Planned states and inputs of one arm over the horizon (paper eq. 9: x, y, z, psi).
string arm
geometry_msgs/Vector3[<=256] positions  # x_1 .. x_N
float64[<=256] yaws  # psi_1 .. psi_N
geometry_msgs/Vector3[<=256] velocities  # u_0 .. u_{N-1}, m/s
float64[<=256] yaw_rates  # rad/s
