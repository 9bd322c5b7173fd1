hpt_add_test(NAME path_store_unit_test SOURCES path_store_test.cc uncertainty_test.cc DEPS hpt::path_store LABELS unit)
