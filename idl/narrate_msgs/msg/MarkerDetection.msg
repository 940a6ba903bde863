# One ArUco marker a camera found, with its pose in that camera's optical frame (x right,
# y down, z forward, m); `mapped`: the marker map knows its id (else no object, no pose).
string camera
int32 id
float64[8] corners  # u0 v0 u1 v1 u2 v2 u3 v3, px, OpenCV's corner order
bool mapped
string object_name  # the object it is on ("" when not mapped)
float64[3] position
float64[4] orientation  # x y z w
float64 reprojection_px
