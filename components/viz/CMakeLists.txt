# narrate viz: a Foxglove WebSocket server (subprotocol foxglove.websocket.v1) for the Foxglove
# app's live view, over websocketpp (header-only) and standalone asio.
find_package(websocketpp REQUIRED CONFIG)  # 0.8.2 (Debian libwebsocketpp-dev)
find_path(ASIO_INCLUDE_DIR asio.hpp REQUIRED)
find_package(Threads REQUIRED)

add_library(narrate_viz STATIC src/server.cpp src/protocol.cpp)
target_include_directories(narrate_viz PUBLIC include PRIVATE src)
target_include_directories(narrate_viz SYSTEM PRIVATE ${ASIO_INCLUDE_DIR})
target_compile_definitions(narrate_viz PRIVATE ASIO_STANDALONE)
target_link_libraries(narrate_viz PUBLIC narrate_core Threads::Threads
                      PRIVATE websocketpp::websocketpp nlohmann_json::nlohmann_json narrate_warnings)
# websocketpp 0.8.2 does not compile as C++20 (template-ids on its constructors and destructors),
# so this library is C++17; its public header is plain C++17 and websocketpp stays in src/.
set_target_properties(narrate_viz PROPERTIES CXX_STANDARD 17)
