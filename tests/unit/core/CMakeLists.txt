hpt_add_test(NAME core_unit_test SOURCES state_vector_test.cc config_test.cc DEPS hpt::core LABELS unit)
