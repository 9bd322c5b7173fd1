# tests/unit/recorder: the MCAP writer, reader and recovery, and the test helpers other recorder
# suites share (real CDR payloads via Fast CDR, a synthetic session with its expected values).
# The helpers link hpt::framework: the generated types register their TypeObjects with it.

hpt_add_library(NAME recorder_testing
  SOURCES support/src/session.cc
  INCLUDE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/support/include"
  PUBLIC_DEPS hpt::recorder hpt::msgs hpt::framework)

hpt_add_test(NAME recorder_unit_test
  SOURCES crc32_test.cc mcap_roundtrip_test.cc mcap_corruption_test.cc mcap_crash_test.cc idl_schema_test.cc
          cdr_helper_test.cc session_recorder_test.cc player_test.cc typed_reading_test.cc
  DEPS hpt::recorder hpt::recorder_testing
  LABELS unit)
