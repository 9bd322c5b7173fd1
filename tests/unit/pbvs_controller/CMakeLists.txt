hpt_add_test(NAME pbvs_controller_unit_test SOURCES pbvs_controller_test.cc
  DEPS hpt::pbvs_controller hpt::pbvs_controller_component LABELS unit)
