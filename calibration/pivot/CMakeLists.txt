hpt_add_library(NAME calib_pivot
  SOURCES src/pivot.cc
  PUBLIC_DEPS hpt::core
  PRIVATE_DEPS Ceres::ceres)
