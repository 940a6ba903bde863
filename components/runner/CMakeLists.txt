# In-process composition of simulator, episode executive and judge (narrate run, narrate bench).
add_library(narrate_runner STATIC src/in_process.cpp src/episode_parts.cpp src/verdict.cpp src/mock_cell.cpp
            src/scene_perception.cpp)
target_include_directories(narrate_runner PUBLIC include)
target_link_libraries(narrate_runner PUBLIC narrate_episode narrate_sim narrate_perception nlohmann_json::nlohmann_json PRIVATE narrate_perception_sim spdlog::spdlog narrate_warnings)
