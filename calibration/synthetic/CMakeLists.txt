hpt_add_library(NAME calib_synthetic
  SOURCES src/synthetic_board.cc src/synthetic_hand_eye.cc
  PUBLIC_DEPS hpt::calib_camera opencv_core
  PRIVATE_DEPS opencv_imgproc)
