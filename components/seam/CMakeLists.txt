# hpt::seam: the seam's geometry from a taught segment (lines, arcs, corners, covariances), its
# smoothing on the seam, and the weld job made from it (resampled points, torch angles, speeds).
hpt_add_library(NAME seam
  SOURCES src/seam.cc src/smooth.cc src/weld_job.cc
  PUBLIC_DEPS hpt::core)
