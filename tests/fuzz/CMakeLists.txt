# libFuzzer targets (HPT_BUILD_FUZZERS, clang).
hpt_add_fuzzer(NAME fuzz_mcap_reader SOURCES ../unit/recorder/fuzz_mcap_reader.cc DEPS hpt::recorder_fuzzable)
hpt_add_fuzzer(NAME fuzz_ddcmp SOURCES fuzz_ddcmp.cc DEPS hpt::puma_alter_fuzzable)
# The path file readers, instrumented for coverage feedback.
if(HPT_BUILD_FUZZERS)
  add_library(hpt_path_files_fuzzable STATIC "${PROJECT_SOURCE_DIR}/components/path_store/src/path.cc")
  target_include_directories(hpt_path_files_fuzzable PUBLIC "${PROJECT_SOURCE_DIR}/components/path_store/include")
  target_compile_features(hpt_path_files_fuzzable PUBLIC cxx_std_20)
  target_compile_options(hpt_path_files_fuzzable PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  target_link_libraries(hpt_path_files_fuzzable PUBLIC hpt::core PRIVATE hpt::warnings)
endif()
hpt_add_fuzzer(NAME fuzz_path_files SOURCES fuzz_path_files.cc DEPS hpt_path_files_fuzzable)
