# System tests: processes, pseudo-terminals, network namespaces, independent readers.
add_subdirectory(framework)
add_subdirectory(robot)
add_subdirectory(recorder)
add_subdirectory(teach)
add_subdirectory(demo)
add_subdirectory(link_loss)
add_subdirectory(two_pc)
add_subdirectory(weld_job_js)
