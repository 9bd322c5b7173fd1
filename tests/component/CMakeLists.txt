# Component tests over Fast DDS shared memory, one folder per area.
add_subdirectory(framework)
add_subdirectory(security)
add_subdirectory(vision)
add_subdirectory(robot)
add_subdirectory(recorder)
add_subdirectory(teach)
