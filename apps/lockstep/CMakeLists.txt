# hpt::lockstep: the lockstep harness (every stage's algorithm stepped on simulated time in one
# process) and its outputs (path files, tables, plots); hpt_lockstep runs an experiment by name.
# The library's target is hpt_lockstep_harness (hpt_lockstep is the app), aliased hpt::lockstep.
hpt_add_library(NAME lockstep_harness
  SOURCES src/lockstep.cc src/output.cc
  PUBLIC_DEPS hpt::sim_world hpt::psvs_grabber hpt::blob_extractor hpt::triangulator hpt::tob_tracker
              hpt::pbvs_controller hpt::path_store hpt::puma_alter
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
add_library(hpt::lockstep ALIAS hpt_lockstep_harness)
hpt_add_app(NAME lockstep SOURCES src/main.cc DEPS hpt::lockstep)
