# hpt::seam: the seam's geometry from a taught segment (lines, arcs, corners, covariances).
hpt_add_library(NAME seam
  SOURCES src/seam.cc
  PUBLIC_DEPS hpt::core)
