hpt_add_library(NAME calib_synthetic
  SOURCES src/synthetic_board.cc
  PUBLIC_DEPS hpt::calib_camera opencv_core
  PRIVATE_DEPS opencv_imgproc)
