# Calibration input from a recorded session: board images and time-aligned robot poses read
# through the recorder's typed reading API (read only). hpt::framework is linked because the
# generated wire types register their TypeObjects with it.
hpt_add_library(NAME calib_recording
  SOURCES src/recording_input.cc
  PUBLIC_DEPS hpt::core opencv_core
  PRIVATE_DEPS hpt::recorder hpt::msgs hpt::framework)
