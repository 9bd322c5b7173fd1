hpt_add_test(NAME testing_unit_test SOURCES process_test.cc DEPS hpt::testing LABELS unit)
