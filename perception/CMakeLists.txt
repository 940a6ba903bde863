# Perception: camera images (RGB, metric depth) to geometry and object poses.
add_library(narrate_perception STATIC src/point_cloud.cpp)
target_include_directories(narrate_perception PUBLIC include)
target_link_libraries(narrate_perception PUBLIC narrate_core PRIVATE narrate_warnings)
