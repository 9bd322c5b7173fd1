hpt_add_test(NAME calib_zhang_test SOURCES zhang_test.cc
  DEPS hpt::calib_camera hpt::calib_synthetic opencv_calib3d LABELS unit)
hpt_add_test(NAME calib_hand_eye_test SOURCES hand_eye_test.cc
  DEPS hpt::calib_hand_eye hpt::calib_synthetic LABELS unit)
hpt_add_test(NAME calib_pivot_test SOURCES pivot_test.cc
  DEPS hpt::calib_pivot hpt::calib_synthetic LABELS unit)
hpt_add_test(NAME calib_corners_test SOURCES corners_test.cc
  DEPS hpt::calib_corners hpt::calib_synthetic LABELS unit)
hpt_add_test(NAME calib_tools_test SOURCES tools_test.cc
  DEPS hpt::calib_tools opencv_imgcodecs LABELS unit)
hpt_add_test(NAME calib_psvs_test SOURCES psvs_calibration_test.cc
  DEPS hpt::calib_psvs hpt::calib_synthetic hpt::calib_tools LABELS unit)
hpt_add_test(NAME calib_recording_test SOURCES recording_test.cc
  DEPS hpt::calib_tools hpt::calib_recording LABELS unit)
