# A box in an object's frame: centre and half sizes along the frame's axes, m (zero: none).
# (IDL names are case-insensitive, so the type is not called Box beside the field `box`.)
geometry_msgs/Vector3 centre
geometry_msgs/Vector3 half_extents
