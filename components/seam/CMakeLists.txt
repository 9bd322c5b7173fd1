# hpt::seam: the seam's geometry from a taught segment (lines, arcs, corners, covariances), its
# smoothing on the seam, and the weld job made from it (resampled points, torch angles, speeds)
# with its JSON file (schema/weld_job.schema.json) and the SHA-256 of the files it came from.
hpt_add_library(NAME seam
  SOURCES src/seam.cc src/smooth.cc src/weld_job.cc src/weld_job_file.cc src/json.cc
  PUBLIC_DEPS hpt::core
  PRIVATE_DEPS OpenSSL::Crypto)
