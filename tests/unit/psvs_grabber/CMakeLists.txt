# Unit tests of hpt::psvs_grabber: the complex-image twin against exact geometry and the shared
# frames, the image sources' error paths, the device clock mapping and the GigE Vision config.
hpt_add_test(NAME psvs_grabber_unit_test
  SOURCES camera_timing_test.cc complex_image_twin_test.cc frame_source_test.cc device_clock_test.cc gige_vision_config_test.cc
  DEPS hpt::psvs_grabber hpt::psvs_grabber_component opencv_imgcodecs opencv_videoio
  LABELS unit)
target_include_directories(psvs_grabber_unit_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/models_vision)
