# Value types shared by the pipeline libraries: scene state (arms, objects), input errors, the
# instruction reader.
add_library(narrate_core STATIC src/scene.cpp src/scene_json.cpp src/error.cpp src/camera.cpp
                                src/json_text.cpp src/instruction.cpp src/tasks.cpp)
target_include_directories(narrate_core PUBLIC include)
target_link_libraries(narrate_core PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json narrate_warnings)
