# Episode executive: the paper's control loop (plan -> formulations -> MPC -> tracker) with the
# sub-task progression, at tracker rate. Knows no simulator and no DDS: joint states in, torques
# and gripper commands out, so the in-process run, the DDS participants and real hardware share it.
add_library(narrate_episode STATIC src/cell.cpp src/executive.cpp src/stages.cpp src/episode.cpp src/plan_file.cpp
            src/language_designer.cpp)
target_include_directories(narrate_episode PUBLIC include PRIVATE src)
target_link_libraries(narrate_episode PUBLIC narrate_mpc narrate_tracker narrate_language
                      PRIVATE narrate_prompts nlohmann_json::nlohmann_json narrate_warnings)
