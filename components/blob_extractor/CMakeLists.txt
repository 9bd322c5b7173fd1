# The blob extractor's algorithm and config (no DDS).
hpt_add_library(NAME blob_extractor
  SOURCES src/blob_extractor.cc src/blob_extractor_config.cc
  PUBLIC_DEPS hpt::core)
