hpt_add_library(NAME calib_synthetic
  SOURCES src/synthetic_board.cc src/synthetic_hand_eye.cc src/synthetic_pivot.cc
  PUBLIC_DEPS hpt::calib_camera hpt::calib_pivot opencv_core
  PRIVATE_DEPS opencv_imgproc)
