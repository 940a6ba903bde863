# The DDS participants (narrate node sim|language|mpc|tracker): thin loops over the episode
# stages and the runner's simulator and plan sides, talking through the IDL types.
add_library(narrate_nodes STATIC src/nodes.cpp src/convert.cpp src/topics.cpp)
target_include_directories(narrate_nodes PUBLIC include PRIVATE src)
target_link_libraries(narrate_nodes PUBLIC narrate_runner narrate_dds
                      PRIVATE narrate_msgs narrate_stop_signal spdlog::spdlog narrate_warnings)
