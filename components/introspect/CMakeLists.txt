# Looking into a running system from outside (narrate topic list|echo, narrate bag): discovery
# of the domain's topics, any run topic's samples printed as JSON, recorded and played back, and
# served live to Foxglove (narrate viz).
add_library(narrate_introspect STATIC src/discover.cpp src/echo.cpp src/to_json.cpp src/any_topic.cpp
                                      src/bag.cpp src/bag_mcap.cpp src/bag_rosbag2.cpp src/bag_sqlite.cpp
                                      src/viz.cpp)
target_include_directories(narrate_introspect PUBLIC include PRIVATE src)
target_link_libraries(narrate_introspect PUBLIC narrate_core PRIVATE narrate_nodes narrate_dds narrate_msgs
                      nlohmann_json::nlohmann_json SQLite::SQLite3 narrate_mcap narrate_msg_definitions
                      narrate_viz yaml-cpp narrate_warnings)
target_compile_definitions(narrate_introspect PRIVATE NARRATE_VERSION="${PROJECT_VERSION}")
