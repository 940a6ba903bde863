# The DDS participants (narrate node sim|robot|language|mpc|tracker|camera|perception): thin loops over the episode
# stages and the runner's simulator and plan sides, talking through the IDL types. One file per
# participant; the simulator's lockstep loop is a state machine of its own (sim_lockstep.cpp,
# tested without DDS); setup, waits and the readiness handshake are shared. OpenCV (a V4L2
# camera's VideoCapture) only in camera_v4l2.cpp.
find_package(OpenCV 4 REQUIRED COMPONENTS core videoio)

# The MPC and tracker participants, and what every participant shares (the cell description,
# the conversions, the waits and the readiness handshake): no simulator, no perception library.
# A real cell runs these beside its own robot side; BuildGraph.* checks what they link.
add_library(narrate_control_nodes STATIC
            src/mpc_node.cpp src/tracker_node.cpp src/setup.cpp src/description.cpp
            src/cell_convert.cpp src/convert.cpp src/waits.cpp src/ready.cpp)
target_include_directories(narrate_control_nodes PUBLIC include PRIVATE src)
target_link_libraries(narrate_control_nodes PUBLIC narrate_episode narrate_dds narrate_msgs
                      PRIVATE narrate_urdf narrate_stop_signal spdlog::spdlog narrate_warnings)
# narrate/runner/in_process.hpp's RunOptions is header-only here: its include path, not its library.
target_include_directories(narrate_control_nodes PUBLIC
                           ${PROJECT_SOURCE_DIR}/components/runner/include)

add_library(narrate_nodes STATIC
            src/sim_node.cpp src/sim_lockstep.cpp src/sim_free_running.cpp src/language_node.cpp
            src/scene_setup.cpp src/perception_judge.cpp src/topics.cpp src/sensor_convert.cpp
            src/camera_node.cpp src/camera_v4l2.cpp src/perception_node.cpp)
target_include_directories(narrate_nodes PUBLIC include PRIVATE src)
target_link_libraries(narrate_nodes PUBLIC narrate_control_nodes narrate_runner narrate_dds
                      PRIVATE narrate_msgs narrate_stop_signal spdlog::spdlog ${OpenCV_LIBS}
                              narrate_warnings)
