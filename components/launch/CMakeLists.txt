# The multi-process launcher: launch files (YAML) and the Supervisor, narrate's one process
# spawner: the participants of narrate launch, the episodes of narrate bench. Knows no DDS.
add_library(narrate_launch STATIC src/launch_file.cpp src/supervisor.cpp src/outcome.cpp)
target_include_directories(narrate_launch PUBLIC include)
# narrate_core is public: the parser throws its InputError.
target_link_libraries(narrate_launch PUBLIC narrate_core narrate_stop_signal
                      PRIVATE yaml-cpp nlohmann_json::nlohmann_json narrate_warnings)
