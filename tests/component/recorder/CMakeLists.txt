# tests/component/recorder: record and replay over Fast DDS shared memory.
hpt_add_test(NAME recorder_component_test SOURCES record_replay_test.cc app_config_test.cc
  DEPS hpt::recorder_dds hpt::recorder_testing LABELS component TIMEOUT 120)
