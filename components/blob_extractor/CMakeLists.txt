# The blob extractor's algorithm and config (no DDS).
hpt_add_library(NAME blob_extractor
  SOURCES src/blob_extractor.cc src/blob_extractor_config.cc
  PUBLIC_DEPS hpt::core)
# Its DDS shell.
hpt_add_component(NAME blob_extractor_component
  SOURCES src/blob_extractor_component.cc
  PUBLIC_DEPS hpt::blob_extractor)
