hpt_add_test(NAME framework_system_test SOURCES frame_check_test.cc launch_test.cc LABELS system TIMEOUT 120)
add_dependencies(framework_system_test hpt_frame_check hpt_launch)

# Every app's command line (exit 2 naming the option, --help 0), hpt_path_tool's angle bounds and
# hpt_vision_offline's skipped image files, run as the real binaries.
hpt_add_test(NAME apps_command_line_test SOURCES apps_command_line_test.cc
  DEPS opencv_imgcodecs opencv_imgproc LABELS system TIMEOUT 300)
add_dependencies(apps_command_line_test hpt_alter_adapter hpt_puma_sim hpt_path_tool hpt_mcap_tool hpt_record
  hpt_replay hpt_world hpt_launch hpt_frame_check hpt_vision_offline hpt_lockstep hpt_calibrate_camera
  hpt_calibrate_hand_eye hpt_calibrate_pivot hpt_calibrate_psvs)
