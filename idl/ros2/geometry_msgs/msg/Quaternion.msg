# A unit quaternion, Hamilton convention, (x, y, z, w).
float64 x
float64 y
float64 z
float64 w
