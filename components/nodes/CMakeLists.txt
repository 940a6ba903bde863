# The DDS participants (narrate node sim|language|mpc|tracker): thin loops over the episode
# stages and the runner's simulator and plan sides, talking through the IDL types. One file per
# participant; the simulator's lockstep loop is a state machine of its own (sim_lockstep.cpp,
# tested without DDS); setup, waits and the readiness handshake are shared.
add_library(narrate_nodes STATIC
            src/sim_node.cpp src/sim_lockstep.cpp src/language_node.cpp src/mpc_node.cpp
            src/tracker_node.cpp src/setup.cpp src/waits.cpp src/ready.cpp src/convert.cpp
            src/topics.cpp src/sensor_convert.cpp)
target_include_directories(narrate_nodes PUBLIC include PRIVATE src)
target_link_libraries(narrate_nodes PUBLIC narrate_runner narrate_dds
                      PRIVATE narrate_msgs narrate_stop_signal spdlog::spdlog narrate_warnings)
