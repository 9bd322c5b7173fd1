# Unit tests of hpt::triangulator: pairing, ordering, eq. (4) round trips, covariance, bad input.
hpt_add_test(NAME triangulator_unit_test
  SOURCES triangulator_test.cc
  DEPS hpt::triangulator
  LABELS unit)
