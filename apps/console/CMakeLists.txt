# hpt_console: the operator's console (Figure 5) in a browser and a Foxglove WebSocket server
# (foxglove.websocket.v1) on one port, with its own DDS participant outside the real-time chain.
# hpt::console_lib: the protocol (no sockets), the civetweb server and the DDS bridge; the page
# is web/ (plain JavaScript and canvas, no library), served from the source tree.
hpt_add_library(NAME console_lib
  SOURCES src/foxglove.cc src/server.cc src/bridge.cc
  PUBLIC_DEPS hpt::core hpt::framework hpt::msgs hpt::recorder hpt::vision_models nlohmann_json::nlohmann_json
  PRIVATE_DEPS hpt::path_store hpt_civetweb fastcdr)
hpt_add_app(NAME console SOURCES src/main.cc DEPS hpt::console_lib hpt::cli)
target_compile_definitions(hpt_console PRIVATE HPT_CONSOLE_WEB_ROOT="${CMAKE_CURRENT_SOURCE_DIR}/web")
