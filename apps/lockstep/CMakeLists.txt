# hpt::lockstep: the lockstep harness (every stage's algorithm stepped on simulated time in one
# process) and its outputs (path files, tables, plots); hpt_lockstep runs an experiment by name.
# The library's target is hpt_lockstep_harness (hpt_lockstep is the app), aliased hpt::lockstep.
# src/recording.cc runs the vision chain and the path recorder over an MCAP recording (hpt::recorder).
hpt_add_library(NAME lockstep_harness
  SOURCES src/lockstep.cc src/output.cc src/recording.cc
  PUBLIC_DEPS hpt::sim_world hpt::psvs_grabber hpt::blob_extractor hpt::triangulator hpt::tob_tracker
              hpt::pbvs_controller hpt::path_store hpt::puma_alter
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs hpt::recorder hpt::msgs hpt::framework)
add_library(hpt::lockstep ALIAS hpt_lockstep_harness)
# The app reads the live session's file (apps/client/session_config.h) for --recording.
hpt_add_app(NAME lockstep SOURCES src/main.cc
  DEPS hpt::lockstep hpt::path_store_component)
target_include_directories(hpt_lockstep PRIVATE ${PROJECT_SOURCE_DIR}/apps/client)
target_compile_definitions(hpt_lockstep PRIVATE HPT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
