# The synthetic disc renderer is compute-heavy test support: a library, built with the build
# type's optimisation (a test's own sources compile at HPT_TEST_OPTIMIZATION).
hpt_add_library(NAME blob_synthetic_discs SOURCES synthetic_discs.cc INCLUDE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
hpt_add_test(NAME blob_extractor_unit_test
  SOURCES blob_extractor_test.cc
  DEPS hpt::blob_extractor hpt::blob_synthetic_discs opencv_core opencv_imgcodecs
  LABELS unit)
