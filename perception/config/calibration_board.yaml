# The calibration board: a grid of ArUco markers (OpenCV DICT_4X4_50) on a flat board, lying on
# the table at the pose below. On the real cell a person puts it there (its centre on the mark,
# its +x along the table's +y: yaw 90 deg), where the table is free in every task's cell (between
# the arms' bases and the stove or sink); the simulator places and draws it the same way.
#
# Marker first_id + row * cols + col has its centre at board x = (col - (cols - 1) / 2) * pitch,
# y = ((rows - 1) / 2 - row) * pitch, z = thickness; its "up" is the board's +y.
name: table_board
dictionary: DICT_4X4_50
rows: 4
cols: 5
first_id: 20
marker_length: 0.0495      # side of the printed black square, m
pitch: 0.075               # marker centre to centre, m
thickness: 0.002           # the printed surface above the table top, m
pose: {x: -0.13, y: 0.0, z: 0.0, yaw_deg: 90.0}  # board centre on the table top, world frame
max_reprojection_px: 1.0   # a calibration with a larger RMS reprojection error is refused
min_markers: 8             # a view showing fewer board markers is refused
