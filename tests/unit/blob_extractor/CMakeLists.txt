hpt_add_test(NAME blob_extractor_unit_test
  SOURCES blob_extractor_test.cc synthetic_discs.cc
  DEPS hpt::blob_extractor opencv_core opencv_imgcodecs
  LABELS unit)
