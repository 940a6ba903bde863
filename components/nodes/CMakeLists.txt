# The DDS participants (narrate node sim|language|mpc|tracker|camera|perception): thin loops over the episode
# stages and the runner's simulator and plan sides, talking through the IDL types. One file per
# participant; the simulator's lockstep loop is a state machine of its own (sim_lockstep.cpp,
# tested without DDS); setup, waits and the readiness handshake are shared. OpenCV (a V4L2
# camera's VideoCapture) only in camera_v4l2.cpp.
find_package(OpenCV 4 REQUIRED COMPONENTS core videoio)
add_library(narrate_nodes STATIC
            src/sim_node.cpp src/sim_lockstep.cpp src/sim_free_running.cpp src/language_node.cpp src/mpc_node.cpp
            src/tracker_node.cpp src/setup.cpp src/cell_convert.cpp src/description.cpp src/waits.cpp src/ready.cpp src/convert.cpp
            src/perception_judge.cpp
            src/topics.cpp src/sensor_convert.cpp src/camera_node.cpp src/camera_v4l2.cpp
            src/perception_node.cpp)
target_include_directories(narrate_nodes PUBLIC include PRIVATE src)
target_link_libraries(narrate_nodes PUBLIC narrate_runner narrate_dds
                      PRIVATE narrate_msgs narrate_stop_signal spdlog::spdlog ${OpenCV_LIBS}
                              narrate_warnings)
