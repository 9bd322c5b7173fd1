hpt_add_test(NAME framework_unit_test SOURCES participant_config_test.cc msg_conversions_test.cc domain_lease_test.cc
  DEPS hpt::framework hpt::testing LABELS unit)
