# In-process composition of simulator, episode executive and judge (narrate run, narrate bench).
# The plan side alone (episode_plan.hpp), the run options' checks and the verdict's JSON: what
# the language participant runs, no simulator. RunOptions (in_process.hpp) is header-only here.
add_library(narrate_plan STATIC src/episode_plan.cpp src/perception_options.cpp src/verdict.cpp)
target_include_directories(narrate_plan PUBLIC include)
target_link_libraries(narrate_plan PUBLIC narrate_episode nlohmann_json::nlohmann_json
                                   PRIVATE narrate_perception narrate_warnings)

# The perception block (perception_block.hpp), built from data: what the perception participant
# runs, no simulator (the robot self-filter renders with narrate_sim_render, which has no
# physics).
add_library(narrate_perception_block STATIC src/perception_block.cpp)
target_include_directories(narrate_perception_block PUBLIC include)
target_link_libraries(narrate_perception_block PUBLIC narrate_plan narrate_episode narrate_perception
                      PRIVATE narrate_sim_render spdlog::spdlog narrate_warnings)

add_library(narrate_runner STATIC src/in_process.cpp src/episode_parts.cpp src/mock_cell.cpp
            src/scene_perception.cpp)
target_include_directories(narrate_runner PUBLIC include)
target_link_libraries(narrate_runner PUBLIC narrate_plan narrate_perception_block narrate_episode narrate_sim narrate_perception nlohmann_json::nlohmann_json PRIVATE narrate_perception_sim spdlog::spdlog narrate_warnings)
