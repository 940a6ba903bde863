# The Optimization Designer dialect (DESIGN §5): OD answers parsed (never executed), checked and
# lowered into a symbolic graph with exact derivatives.
add_library(narrate_dialect STATIC
  src/diagnostic.cpp src/od_answer.cpp src/lexer.cpp src/parser.cpp src/lower.cpp
  src/formulation.cpp src/suggest.cpp src/keep_out.cpp)
target_include_directories(narrate_dialect PUBLIC include PRIVATE src)
target_link_libraries(narrate_dialect PUBLIC narrate_core narrate_symbolic
                      PRIVATE nlohmann_json::nlohmann_json narrate_warnings)
