# hpt::triangulator: the algorithm layer (pairing on scan lines, undistortion, eq. (4),
# covariance). The DDS shell comes with the framework.
hpt_add_library(NAME triangulator
  SOURCES src/triangulator.cc
  PUBLIC_DEPS hpt::core hpt::vision_models)
# Its DDS shell.
hpt_add_component(NAME triangulator_component
  SOURCES src/triangulator_component.cc
  PUBLIC_DEPS hpt::triangulator)
