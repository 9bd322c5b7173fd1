hpt_add_test(NAME sim_world_unit_test SOURCES sim_world_test.cc DEPS hpt::sim_world LABELS unit)
# The DDS shell over shared memory.
hpt_add_test(NAME sim_world_component_test SOURCES sim_world_component_test.cc
  DEPS hpt::sim_world_component LABELS component)
