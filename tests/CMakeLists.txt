# unit/ (algorithms), component/ (over Fast DDS shared memory), system/ (processes, pseudo-terminals,
# network namespaces), bench/ (benchmarks, never run as tests), testing/ (the helper library).
add_subdirectory(testing)
add_subdirectory(unit)
add_subdirectory(component)
add_subdirectory(system)
add_subdirectory(bench)
