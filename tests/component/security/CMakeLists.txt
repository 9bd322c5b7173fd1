# DDS Security: keystores from tools/hpt_keys, secured participants on loopback and shared memory.
hpt_add_test(NAME security_component_test SOURCES security_test.cc
  DEPS hpt::framework LABELS component TIMEOUT 120)
