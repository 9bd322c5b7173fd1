hpt_add_test(NAME teach_component_test
  SOURCES teach_components_test.cc ../../unit/blob_extractor/synthetic_discs.cc
  DEPS hpt::blob_extractor_component hpt::pbvs_controller_component hpt::path_store_component
  LABELS component TIMEOUT 60)
target_include_directories(teach_component_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/blob_extractor)
