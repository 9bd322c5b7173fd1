# Unit tests of hpt::vision_models: the PSVS camera (eqs. 1-6, distortion, calibration file) and
# the TOB model (eqs. 7-9, identification), against the shared fixtures.
hpt_add_test(NAME models_vision_unit_test
  SOURCES psvs_camera_test.cc tob_model_test.cc
  DEPS hpt::vision_models
  LABELS unit)
