hpt_add_library(NAME calib_corners
  SOURCES src/chessboard_corners.cc
  PUBLIC_DEPS hpt::core Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_calib3d)
