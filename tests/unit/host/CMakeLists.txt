hpt_add_test(NAME host_unit_test SOURCES host_timing_test.cc DEPS hpt::host LABELS unit)
