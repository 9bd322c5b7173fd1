# hpt::vision_models: the PSVS camera model (eqs. 1-6, distortion, calibration file) and the TOB
# model (eqs. 7-9), shared by the renderer, the triangulator, the tracker and calibration.
hpt_add_library(NAME vision_models
  SOURCES src/psvs_camera.cc src/tob_model.cc src/disc_imaging.cc
  PUBLIC_DEPS hpt::core Eigen3::Eigen
  PRIVATE_DEPS opencv_core)
