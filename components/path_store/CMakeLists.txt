# The path store's algorithms (recording, path files, playback, error statistics; no DDS).
hpt_add_library(NAME path_store
  SOURCES src/path.cc src/path_recorder.cc src/path_player.cc src/path_errors.cc src/uncertainty.cc
  PUBLIC_DEPS hpt::core)
# The path file readers again, instrumented for libFuzzer (tests/fuzz/CMakeLists.txt:
# fuzz_path_files).
hpt_add_fuzzable(NAME path_files SOURCES src/path.cc src/uncertainty.cc PUBLIC_DEPS hpt::core)
# Its DDS shell.
hpt_add_component(NAME path_store_component
  SOURCES src/path_store_component.cc
  PUBLIC_DEPS hpt::path_store)
