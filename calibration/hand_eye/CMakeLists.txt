hpt_add_library(NAME calib_hand_eye
  SOURCES src/hand_eye.cc
  PUBLIC_DEPS hpt::calib_camera hpt::core
  PRIVATE_DEPS Ceres::ceres opencv_calib3d)
