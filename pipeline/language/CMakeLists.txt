# Language module (paper §IV): Task Planner and Optimization Designer over LLM backends
# (OpenAI-compatible HTTP, offline rule-based planner, recorded cassettes).
find_package(CURL REQUIRED)
add_library(narrate_language STATIC src/openai_backend.cpp src/chat_image.cpp src/cassette.cpp src/plan.cpp src/designers.cpp
            src/backends.cpp src/offline_backend.cpp src/scene_description.cpp src/offline/scene_text.cpp src/offline/task_rules.cpp
            src/offline/motion_rules.cpp src/offline/feedback_rules.cpp)
target_include_directories(narrate_language PUBLIC include PRIVATE src)
target_link_libraries(narrate_language PUBLIC narrate_core narrate_dialect
                      PRIVATE CURL::libcurl nlohmann_json::nlohmann_json spdlog::spdlog
                              narrate_warnings)
