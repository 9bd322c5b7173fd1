hpt_add_test(NAME framework_system_test SOURCES frame_check_test.cc launch_test.cc LABELS system TIMEOUT 120)
add_dependencies(framework_system_test hpt_frame_check hpt_launch)
