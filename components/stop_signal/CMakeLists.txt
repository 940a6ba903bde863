# The process's one handler of SIGINT and SIGTERM (narrate::StopSignal), used by the
# participants, the CLI's long commands and the launch supervisor.
add_library(narrate_stop_signal STATIC src/stop_signal.cpp)
target_include_directories(narrate_stop_signal PUBLIC include)
target_link_libraries(narrate_stop_signal PRIVATE narrate_warnings)
