# The one URDF validator (structure, elements, values, the tree; file and line in every message)
# and the cell URDF composer (several robots under one world link),
# that the simulator and the tracker both use. tinyxml2 stays inside the .cpp.
find_package(tinyxml2 REQUIRED)
add_library(narrate_urdf STATIC src/validator.cpp src/compose.cpp)
target_include_directories(narrate_urdf PUBLIC include)
target_link_libraries(narrate_urdf PUBLIC narrate_core
                      PRIVATE Eigen3::Eigen tinyxml2::tinyxml2 narrate_warnings)
