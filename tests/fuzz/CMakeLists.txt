# libFuzzer targets (HPT_BUILD_FUZZERS, clang).
