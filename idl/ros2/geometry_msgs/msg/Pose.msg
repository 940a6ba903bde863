# A position and orientation.
Point position
Quaternion orientation
