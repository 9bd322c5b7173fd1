hpt_add_test(NAME teach_component_test
  SOURCES teach_components_test.cc
  DEPS hpt::blob_extractor_component hpt::pbvs_controller_component hpt::path_store_component
       hpt::blob_synthetic_discs
  LABELS component TIMEOUT 60)
