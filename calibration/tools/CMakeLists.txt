# The calibration apps' tool layer (folder and CSV input, YAML/PNG output, reports).
hpt_add_library(NAME calib_tools
  SOURCES src/tool_io.cc src/camera_tool.cc src/hand_eye_tool.cc src/pivot_tool.cc src/psvs_tool.cc
  PUBLIC_DEPS hpt::calib_camera hpt::calib_corners hpt::calib_synthetic hpt::calib_hand_eye hpt::calib_pivot hpt::calib_psvs hpt::calib_recording
    hpt::core opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_calib3d)
