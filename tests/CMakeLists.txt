# unit/ (algorithms), component/ (over Fast DDS shared memory), system/ (processes, pseudo-terminals,
# network namespaces), bench/ (benchmarks, never run as tests), testing/ (the helper library).
add_subdirectory(testing)
add_subdirectory(unit)
add_subdirectory(component)
add_subdirectory(system)
add_subdirectory(bench)
add_subdirectory(tools/link_fault)

# The libFuzzer targets (tests/fuzz), built with clang and sanitizers in build/fuzz and run for a
# bounded number of inputs each; a crash or sanitizer report fails this test.
add_test(NAME FuzzTargets.RunBoundedInputsWithoutCrash COMMAND "${PROJECT_SOURCE_DIR}/tools/run_fuzzers.sh" 5000)
set_tests_properties(FuzzTargets.RunBoundedInputsWithoutCrash PROPERTIES TIMEOUT 1500 LABELS fuzz)

# tools/quiet_host.sh against a directory laid out as /sys (the machine's own monitors untouched).
add_test(NAME QuietHost.PausesDamonMonitorsAroundACommandAndRestoresThem
         COMMAND "${PROJECT_SOURCE_DIR}/tests/tools/quiet_host_test.sh")
set_tests_properties(QuietHost.PausesDamonMonitorsAroundACommandAndRestoresThem PROPERTIES TIMEOUT 60 LABELS unit)
