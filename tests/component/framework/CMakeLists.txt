hpt_add_test(NAME framework_component_test SOURCES wire_types_test.cc locators_test.cc
  DEPS hpt::framework LABELS component TIMEOUT 60)
