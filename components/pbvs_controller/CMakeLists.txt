# The PBVS controller's algorithm and config (no DDS).
hpt_add_library(NAME pbvs_controller
  SOURCES src/pbvs_controller.cc src/pbvs_config.cc
  PUBLIC_DEPS hpt::core)
# Its DDS shell.
hpt_add_component(NAME pbvs_controller_component
  SOURCES src/pbvs_component.cc
  PUBLIC_DEPS hpt::pbvs_controller)
