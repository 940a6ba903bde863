# Marker map of the cell: which ArUco marker (OpenCV DICT_4X4_50) is printed on which object and
# face. The markers encode the cube's colour, as on the paper's real cell.
#
#   id             the marker's id in DICT_4X4_50 (0-49)
#   object         the object it is printed on
#   face           +x, -x, +y, -y, +z, -z of the object frame, or "any" when every face carries
#                  the same marker (the face is then found from the marker's pose)
#   marker_length  side of the printed black square, border included, m
#   edge           the cube's edge, m: its centre lies edge / 2 behind the face
#
# On every face the marker is centred; its "up" (the top row as printed) points along the
# object's +z on the four side faces and along its +y on the top and bottom faces.
# The simulated cubes carry their marker on all six faces over the middle 66 % of the face:
# 0.66 * 0.04 m = 0.0264 m (a test checks this map against the simulator's scenes).
dictionary: DICT_4X4_50
markers:
  - {id: 1, object: blue_cube, face: any, marker_length: 0.0264, edge: 0.04}
  - {id: 2, object: red_cube, face: any, marker_length: 0.0264, edge: 0.04}
  - {id: 3, object: green_cube, face: any, marker_length: 0.0264, edge: 0.04}
  - {id: 4, object: orange_cube, face: any, marker_length: 0.0264, edge: 0.04}
