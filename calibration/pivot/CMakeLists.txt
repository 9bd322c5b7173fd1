hpt_add_library(NAME calib_pivot
  SOURCES src/pivot.cc
  PUBLIC_DEPS hpt::core
  PRIVATE_DEPS Ceres::ceres)
hpt_add_app(NAME calibrate_pivot SOURCES app/main.cc DEPS hpt::calib_tools hpt::cli)
