# An axis-aligned box in a link's frame.
geometry_msgs/Vector3 centre  # m
geometry_msgs/Vector3 half_extents  # m
