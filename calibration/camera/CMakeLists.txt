hpt_add_library(NAME calib_camera
  SOURCES src/pinhole_camera.cc src/zhang.cc
  PUBLIC_DEPS hpt::core Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres)
hpt_add_app(NAME calibrate_camera SOURCES app/main.cc DEPS hpt::calib_tools hpt::cli)
