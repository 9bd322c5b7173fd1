hpt_add_test(NAME demo_report_unit_test SOURCES demo_report_test.cc DEPS hpt::demo_report LABELS unit)
