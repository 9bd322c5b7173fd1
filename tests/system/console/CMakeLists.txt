# tests/system/console: hpt_console against a small live session over shared memory
# (hpt_console_test_session: the real vision components, PBVS and path store), spoken to by
# independent clients: Foxglove's own client (@foxglove/ws-protocol's FoxgloveClient:
# foxglove_client_test), Node's `ws` (the Foxglove protocol, the CDR payloads decoded with
# @foxglove/omgidl-serialization from the advertised IDL) and playwright-core driving Debian's
# chromium on the console's page; tls_test serves both over TLS (a certificate the openssl command
# makes for the run). The npm packages are installed in this folder by
# `tools/setup.sh --with-test-tools`; without them, node or chromium the tests are skipped (77).
hpt_add_app(NAME console_test_session SOURCES session_main.cc
  DEPS hpt::psvs_grabber_component hpt::blob_extractor_component hpt::tob_tracker_component
       hpt::pbvs_controller_component hpt::path_store_component hpt::cli)

find_program(HPT_NODE node)
set(HPT_CONSOLE_JS_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
foreach(script protocol page tls foxglove_client)
  if(HPT_NODE)
    add_test(NAME console_${script}_test
      COMMAND "${HPT_NODE}" "${CMAKE_CURRENT_SOURCE_DIR}/${script}_test.mjs"
              "$<TARGET_FILE:hpt_console>" "$<TARGET_FILE:hpt_console_test_session>"
              "${CMAKE_CURRENT_BINARY_DIR}/artifacts")
  else()
    add_test(NAME console_${script}_test COMMAND sh -c "echo 'SKIP: node is not installed (tools/setup.sh installs it)'; exit 77")
  endif()
  set_tests_properties(console_${script}_test PROPERTIES LABELS system SKIP_RETURN_CODE 77 TIMEOUT 120)
endforeach()

# The console on a replayed recording: hpt_record, then hpt_replay on another domain.
if(HPT_NODE)
  add_test(NAME console_replay_test
    COMMAND "${HPT_NODE}" "${CMAKE_CURRENT_SOURCE_DIR}/replay_test.mjs" "$<TARGET_FILE:hpt_console>"
            "$<TARGET_FILE:hpt_console_test_session>" "$<TARGET_FILE:hpt_record>" "$<TARGET_FILE:hpt_replay>"
            "${CMAKE_CURRENT_BINARY_DIR}/artifacts")
else()
  add_test(NAME console_replay_test COMMAND sh -c "echo 'SKIP: node is not installed (tools/setup.sh installs it)'; exit 77")
endif()
set_tests_properties(console_replay_test PROPERTIES LABELS system SKIP_RETURN_CODE 77 TIMEOUT 120
                     ENVIRONMENT SKIP_DEFAULT_XML_FILE=1)

# hpt_demo --console: the live session (real time: the realtime label's lock) with the console the
# demo serves, read by the same independent client.
if(HPT_NODE)
  add_test(NAME console_demo_test
    COMMAND "${HPT_NODE}" "${CMAKE_CURRENT_SOURCE_DIR}/demo_test.mjs" "$<TARGET_FILE:hpt_demo>"
            "${CMAKE_CURRENT_BINARY_DIR}/artifacts")
else()
  add_test(NAME console_demo_test COMMAND sh -c "echo 'SKIP: node is not installed (tools/setup.sh installs it)'; exit 77")
endif()
set_tests_properties(console_demo_test PROPERTIES LABELS realtime SKIP_RETURN_CODE 77 TIMEOUT 240
                     RESOURCE_LOCK hpt_realtime COST 1000 ENVIRONMENT SKIP_DEFAULT_XML_FILE=1)
add_dependencies(hpt_realtime_tests hpt_demo hpt_client hpt_world hpt_puma_sim hpt_alter_adapter hpt_launch)
