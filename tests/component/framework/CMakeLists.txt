hpt_add_test(NAME framework_component_test SOURCES wire_types_test.cc locators_test.cc clock_sync_test.cc
  DEPS hpt::framework LABELS component TIMEOUT 60)

# The server end of clock_sync_test, run in a time namespace.
add_executable(hpt_clock_sync_server clock_sync_server_main.cc)
target_link_libraries(hpt_clock_sync_server PRIVATE hpt::framework hpt::warnings hpt_link_options)
set_target_properties(hpt_clock_sync_server PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests"
  CXX_EXTENSIONS OFF)
add_dependencies(framework_component_test hpt_clock_sync_server)
target_compile_definitions(framework_component_test PRIVATE
  HPT_CLOCK_SYNC_SERVER_PATH="$<TARGET_FILE:hpt_clock_sync_server>")
