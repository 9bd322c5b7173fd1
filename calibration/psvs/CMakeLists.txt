hpt_add_library(NAME calib_psvs
  SOURCES src/psvs_calibration.cc
  PUBLIC_DEPS hpt::calib_camera hpt::vision_models hpt::core
  PRIVATE_DEPS Ceres::ceres)
hpt_add_app(NAME calibrate_psvs SOURCES app/main.cc DEPS hpt::calib_tools hpt::cli)
