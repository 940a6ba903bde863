# The DDS participants (narrate node sim|robot|language|mpc|tracker|camera|perception): thin loops over the episode
# stages and the runner's simulator and plan sides, talking through the IDL types. One file per
# participant; the simulator's lockstep loop is a state machine of its own (sim_lockstep.cpp,
# tested without DDS); setup, waits and the readiness handshake are shared. OpenCV (a V4L2
# camera's VideoCapture) only in camera_v4l2.cpp.
find_package(OpenCV 4 REQUIRED COMPONENTS core videoio)

# The MPC and tracker participants, and what every participant shares (the cell description,
# the conversions, ROS stamps and the viewers' frames and markers, the waits and the readiness
# handshake): no simulator, no perception library.
# A real cell runs these beside its own robot side; BuildGraph.* checks what they link.
add_library(narrate_control_nodes STATIC
            src/mpc_node.cpp src/tracker_node.cpp src/setup.cpp src/description.cpp
            src/cell_convert.cpp src/convert.cpp src/waits.cpp src/ready.cpp src/ros_time.cpp
            src/viewer_msgs.cpp)
target_include_directories(narrate_control_nodes PUBLIC include PRIVATE src)
target_link_libraries(narrate_control_nodes PUBLIC narrate_episode narrate_dds narrate_msgs
                      PRIVATE narrate_urdf narrate_stop_signal spdlog::spdlog narrate_warnings)
# narrate/runner/in_process.hpp's RunOptions is header-only here: its include path, not its library.
target_include_directories(narrate_control_nodes PUBLIC
                           ${PROJECT_SOURCE_DIR}/components/runner/include)

# The camera and perception types on the bus (sensor_msgs, markers, clouds) and back.
add_library(narrate_sensor_nodes STATIC src/sensor_convert.cpp)
target_include_directories(narrate_sensor_nodes PRIVATE src)
target_link_libraries(narrate_sensor_nodes PUBLIC narrate_perception narrate_msgs
                      PRIVATE narrate_control_nodes narrate_warnings)  # ros_time.cpp

# The language participant: the plan side of an episode (narrate_plan), no simulator; it reads
# the front camera's image with --vision.
add_library(narrate_language_nodes STATIC src/language_node.cpp)
target_include_directories(narrate_language_nodes PUBLIC include PRIVATE src)
target_link_libraries(narrate_language_nodes PUBLIC narrate_control_nodes narrate_plan
                      PRIVATE narrate_sensor_nodes narrate_msgs narrate_stop_signal
                              spdlog::spdlog narrate_warnings)

# The perception participant: the perception block (narrate_perception_block), no simulator; it
# learns the cell from /robot/cell, /perception/cell and the cameras' calibrations.
add_library(narrate_perception_nodes STATIC src/perception_node.cpp)
target_include_directories(narrate_perception_nodes PUBLIC include PRIVATE src)
target_link_libraries(narrate_perception_nodes PUBLIC narrate_control_nodes
                                                 narrate_perception_block
                      PRIVATE narrate_sensor_nodes narrate_msgs narrate_stop_signal
                              spdlog::spdlog narrate_warnings)

add_library(narrate_nodes STATIC
            src/sim_node.cpp src/sim_lockstep.cpp src/sim_free_running.cpp src/cell_frames.cpp
            src/scene_setup.cpp src/perception_judge.cpp src/topics.cpp
            src/camera_node.cpp src/camera_v4l2.cpp)
target_include_directories(narrate_nodes PUBLIC include PRIVATE src)
target_link_libraries(narrate_nodes PUBLIC narrate_control_nodes narrate_language_nodes
                      narrate_perception_nodes narrate_sensor_nodes narrate_runner narrate_dds
                      PRIVATE narrate_msgs narrate_stop_signal spdlog::spdlog ${OpenCV_LIBS}
                              narrate_warnings)
