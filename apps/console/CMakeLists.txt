# hpt_console: the operator's console (Figure 5) in a browser and a Foxglove WebSocket server
# (foxglove.websocket.v1) on one port, with its own DDS participant outside the real-time chain.
# hpt::console_lib: the protocol (no sockets), the civetweb server and the DDS bridge; the page
# is web/ (plain JavaScript and canvas, no library), served from the source tree.
hpt_add_library(NAME console_lib
  SOURCES src/foxglove.cc src/server.cc src/bridge.cc src/console.cc
  PUBLIC_DEPS hpt::core hpt::framework hpt::msgs hpt::recorder hpt::vision_models nlohmann_json::nlohmann_json
  PRIVATE_DEPS hpt::path_store hpt_civetweb fastcdr OpenSSL::SSL ${CMAKE_DL_LIBS})
hpt_add_app(NAME console SOURCES src/main.cc DEPS hpt::console_lib hpt::cli)
# TLS (--tls) with civetweb 1.15 and OpenSSL 3: the module hpt_console loads before civetweb's
# TLS starts (src/openssl3_compat.cc says why), named libssl.so by its SONAME, in lib/.
add_library(hpt_openssl3_compat MODULE src/openssl3_compat.cc)
target_link_libraries(hpt_openssl3_compat PRIVATE OpenSSL::SSL hpt::warnings)
target_link_options(hpt_openssl3_compat PRIVATE "-Wl,-soname,libssl.so")
set_target_properties(hpt_openssl3_compat PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
add_dependencies(hpt_console hpt_openssl3_compat)
target_compile_definitions(hpt_console PRIVATE HPT_CONSOLE_WEB_ROOT="${CMAKE_CURRENT_SOURCE_DIR}/web"
                                               HPT_OPENSSL3_COMPAT="$<TARGET_FILE:hpt_openssl3_compat>")
