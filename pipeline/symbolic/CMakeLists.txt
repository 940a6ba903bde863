# Scalar expression graphs with exact symbolic first/second derivatives, compiled to a batched tape.
add_library(narrate_symbolic STATIC src/graph.cpp src/derivatives.cpp src/tape.cpp)
target_include_directories(narrate_symbolic PUBLIC include)
target_link_libraries(narrate_symbolic PRIVATE narrate_warnings)
