# An object's shape as the planner is told it, in its frame (x along its yaw); zero: not told.
BoxShape box  # bounding box of its solid parts
float64 rim_height  # a container: top of its wall above the frame, m
float64 floor_height  # a container: its inside floor above the frame, m
float64 inner_radius  # a round container: inside of its wall, m
float64 outer_radius  # a round container or plate (a burner): outside radius, m
BoxShape basin  # an open basin's inside (a sink; its frame at the opening)
