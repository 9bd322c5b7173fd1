hpt_add_test(NAME core_unit_test SOURCES state_vector_test.cc config_test.cc clock_offset_test.cc off_thread_sink_test.cc realtime_test.cc DEPS hpt::core
  LABELS unit)

# The remote end of clock_offset_test's exchanges, run in a time namespace.
add_executable(hpt_clock_echo clock_echo_main.cc)
target_link_libraries(hpt_clock_echo PRIVATE hpt::core hpt::warnings)
set_target_properties(hpt_clock_echo PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests" CXX_EXTENSIONS OFF)
add_dependencies(core_unit_test hpt_clock_echo)
target_compile_definitions(core_unit_test PRIVATE HPT_CLOCK_ECHO_PATH="$<TARGET_FILE:hpt_clock_echo>")
