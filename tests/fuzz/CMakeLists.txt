# libFuzzer targets (HPT_BUILD_FUZZERS, clang).
hpt_add_fuzzer(NAME fuzz_mcap_reader SOURCES ../unit/recorder/fuzz_mcap_reader.cc DEPS hpt::recorder_fuzzable)
hpt_add_fuzzer(NAME fuzz_ddcmp SOURCES fuzz_ddcmp.cc DEPS hpt::puma_alter_fuzzable)
hpt_add_fuzzer(NAME fuzz_path_files SOURCES fuzz_path_files.cc DEPS hpt::path_files_fuzzable)
