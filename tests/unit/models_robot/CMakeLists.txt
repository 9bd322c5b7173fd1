# Unit tests of hpt::robot_models: PUMA 761 FK/IK/Jacobian/limits/singularities, PUMA 560 FK.
hpt_add_test(NAME models_robot_test
  SOURCES puma761_test.cc puma560_test.cc
  DEPS hpt::robot_models
  LABELS unit)
