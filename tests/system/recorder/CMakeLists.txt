# tests/system/recorder: recordings checked by an independent MCAP reader (the upstream @mcap/core
# and @foxglove/omgidl-* npm packages, installed in tests/system/mcap_js by
# `tools/setup.sh --with-test-tools`), and recorder processes killed mid-session.

# The C++ side: writes the synthetic session (zstd, lz4, none) and the expected decoded values.
hpt_add_app(NAME recorder_write_session SOURCES write_session_main.cc DEPS hpt::recorder_testing)

set(HPT_RECORDER_JS_DIR "${PROJECT_SOURCE_DIR}/tests/system/mcap_js")
set(HPT_RECORDER_JS_SESSION "${CMAKE_CURRENT_BINARY_DIR}/js_session")
add_test(NAME recorder_js_write_session COMMAND hpt_recorder_write_session "${HPT_RECORDER_JS_SESSION}")
set_tests_properties(recorder_js_write_session PROPERTIES
  FIXTURES_SETUP recorder_js_session LABELS system TIMEOUT 60)

# hpt_recorder_add_node_test(NAME <test> SCRIPT <file.mjs> [ARGS ...]): runs a Node.js script of
# tests/system/mcap_js after the session fixture. The script exits 77 (reported as skipped) only
# when the npm packages are not installed; without `node` the test is skipped the same way.
function(hpt_recorder_add_node_test)
  cmake_parse_arguments(ARG "" "NAME;SCRIPT" "ARGS" ${ARGN})
  if(ARG_UNPARSED_ARGUMENTS OR NOT ARG_NAME OR NOT ARG_SCRIPT)
    message(FATAL_ERROR "hpt_recorder_add_node_test: bad arguments ${ARGN}")
  endif()
  find_program(HPT_NODE node)
  if(HPT_NODE)
    add_test(NAME ${ARG_NAME} COMMAND "${HPT_NODE}" "${HPT_RECORDER_JS_DIR}/${ARG_SCRIPT}" ${ARG_ARGS})
  else()
    add_test(NAME ${ARG_NAME} COMMAND sh -c "echo 'SKIP: node is not installed (tools/setup.sh installs it)'; exit 77")
  endif()
  set_tests_properties(${ARG_NAME} PROPERTIES FIXTURES_REQUIRED recorder_js_session LABELS system
    SKIP_RETURN_CODE 77 TIMEOUT 120)
endfunction()

hpt_recorder_add_node_test(NAME recorder_js_independent_reader SCRIPT check_recording.mjs
  ARGS "${HPT_RECORDER_JS_SESSION}/expected.json"
       "${HPT_RECORDER_JS_SESSION}/session_none.mcap"
       "${HPT_RECORDER_JS_SESSION}/session_lz4.mcap"
       "${HPT_RECORDER_JS_SESSION}/session_zstd.mcap")

# The real hpt_record killed with SIGKILL, then hpt_mcap_tool check and recover.
# hpt_mcap_tool info on a recording with a corrupted chunk.
hpt_add_test(NAME recorder_system_test SOURCES record_process_test.cc mcap_tool_info_test.cc
  DEPS hpt::recorder hpt::framework LABELS system TIMEOUT 120)
add_dependencies(recorder_system_test hpt_record hpt_mcap_tool)

# A live teaching session (hpt_demo's processes) recorded by hpt_record, replayed by hpt_replay to
# typed and raw subscribers, and re-taught by hpt_lockstep --recording. REALTIME: real time.
hpt_add_test(NAME recorder_teach_session_test SOURCES teach_session_test.cc
  DEPS hpt::recorder hpt::recorder_testing hpt::framework hpt::path_store hpt::host LABELS system TIMEOUT 300 REALTIME)
add_dependencies(recorder_teach_session_test hpt_record hpt_replay hpt_lockstep hpt_demo hpt_client hpt_world
  hpt_puma_sim hpt_alter_adapter hpt_launch)
