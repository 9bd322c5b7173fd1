# Benchmarks (never run as tests), one folder per area.
add_subdirectory(framework)
add_subdirectory(vision)
add_subdirectory(vision_blob)
add_subdirectory(robot)
add_subdirectory(recorder)
add_subdirectory(calibration)
add_subdirectory(teach)
add_subdirectory(demo)
