# Component tests of the vision shells over Fast DDS shared memory, and the chain
# grabber -> blob extractor -> triangulator -> tracker.
hpt_add_test(NAME vision_component_test
  SOURCES vision_components_test.cc
  DEPS hpt::psvs_grabber_component hpt::blob_extractor_component hpt::triangulator_component
       hpt::tob_tracker_component
  LABELS component TIMEOUT 90)
