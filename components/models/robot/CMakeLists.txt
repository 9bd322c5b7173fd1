# hpt::robot_models: the PUMA 761 arm (Craig's modified DH, FK, closed-form IK, Jacobian, limits,
# singularities) and the PUMA 560 (Corke's standard DH) used as a published-value fixture.
hpt_add_library(NAME robot_models
  SOURCES src/puma_dh.cc src/puma761.cc src/puma560.cc
  PUBLIC_DEPS hpt::core Eigen3::Eigen)
