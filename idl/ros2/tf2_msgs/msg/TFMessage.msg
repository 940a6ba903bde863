# Frames in their parents (/tf: moving ones, /tf_static: fixed ones, latched).
geometry_msgs/TransformStamped[] transforms
