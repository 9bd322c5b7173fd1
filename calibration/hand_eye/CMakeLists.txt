hpt_add_library(NAME calib_hand_eye
  SOURCES src/hand_eye.cc
  PUBLIC_DEPS hpt::calib_camera hpt::core
  PRIVATE_DEPS Ceres::ceres opencv_calib3d)
hpt_add_app(NAME calibrate_hand_eye SOURCES app/main.cc DEPS hpt::calib_tools hpt::cli)
