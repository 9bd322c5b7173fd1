add_subdirectory(vision)
add_subdirectory(robot)
