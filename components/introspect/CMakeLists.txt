# Looking into a running system from outside (narrate topic list|echo): discovery of the
# domain's topics, and any run topic's samples printed as JSON.
add_library(narrate_introspect STATIC src/discover.cpp src/echo.cpp src/to_json.cpp)
target_include_directories(narrate_introspect PUBLIC include PRIVATE src)
target_link_libraries(narrate_introspect PUBLIC narrate_core PRIVATE narrate_nodes narrate_dds narrate_msgs
                      nlohmann_json::nlohmann_json narrate_warnings)
