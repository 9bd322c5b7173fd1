hpt_add_test(NAME seam_unit_test SOURCES seam_test.cc DEPS hpt::seam LABELS unit)
