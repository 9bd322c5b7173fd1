# Unit tests of hpt::tob_tracker: identification, eqs. (7)-(9), flange interpolation, uncertainty;
# the seeded Monte Carlo of the whole chain on the complex-image twin; the shared frames.
hpt_add_test(NAME tob_tracker_unit_test
  SOURCES tob_tracker_test.cc
  DEPS hpt::tob_tracker hpt::tob_tracker_component hpt::triangulator
  LABELS unit)
hpt_add_test(NAME vision_chain_unit_test
  SOURCES twin_monte_carlo_test.cc shared_frames_test.cc failure_modes_test.cc
  DEPS hpt::tob_tracker hpt::triangulator hpt::blob_extractor hpt::psvs_grabber opencv_imgproc opencv_imgcodecs
  LABELS unit)
target_include_directories(vision_chain_unit_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/models_vision)
