# Thin components: the `narrate` CLI, the in-process runner (and, later, the DDS participants).
add_subdirectory(runner)
add_subdirectory(stop_signal)  # the one SIGINT/SIGTERM handler
add_subdirectory(dds)    # Fast DDS for the participants
add_subdirectory(mcap)  # MCAP bags: writer and reader (the spec, libzstd)
add_subdirectory(nodes)  # narrate node sim|language|mpc|tracker
add_subdirectory(launch)  # narrate launch: launch files and the process Supervisor
add_subdirectory(introspect)  # narrate topic list|echo
add_subdirectory(viz)  # narrate viz: the Foxglove WebSocket server
add_executable(narrate cli/main.cpp cli/args.cpp cli/general_commands.cpp cli/od_commands.cpp
                       cli/mpc_commands.cpp cli/sim_commands.cpp cli/run_commands.cpp
                       cli/bench_commands.cpp cli/bench_results.cpp)
target_link_libraries(narrate PRIVATE narrate_mpc narrate_dialect narrate_core spdlog::spdlog
                                      nlohmann_json::nlohmann_json narrate_warnings)
target_link_libraries(narrate PRIVATE narrate_sim narrate_runner narrate_stop_signal)
target_compile_definitions(narrate PRIVATE NARRATE_VERSION="${PROJECT_VERSION}"
                                           NARRATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# narrate launch (components/launch):
target_sources(narrate PRIVATE cli/launch_commands.cpp)
target_link_libraries(narrate PRIVATE narrate_launch)
# narrate node (components/nodes):
target_sources(narrate PRIVATE cli/node_commands.cpp)
target_link_libraries(narrate PRIVATE narrate_nodes)
# narrate topic, narrate bag, narrate viz (components/introspect):
target_sources(narrate PRIVATE cli/topic_commands.cpp cli/bag_commands.cpp cli/viz_commands.cpp)
target_link_libraries(narrate PRIVATE narrate_introspect)
# narrate perception (perception/, the simulated cell):
target_sources(narrate PRIVATE cli/perception_commands.cpp)
target_link_libraries(narrate PRIVATE narrate_perception_sim)
