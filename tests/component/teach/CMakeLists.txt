hpt_add_test(NAME teach_component_test
  SOURCES teach_components_test.cc
  DEPS hpt::blob_extractor_component hpt::pbvs_controller_component hpt::path_store_component
       hpt::blob_synthetic_discs
  LABELS component TIMEOUT 60)
# The client's phase changes keep the operator's settings (apps/client/operator_settings.h).
hpt_add_test(NAME client_settings_component_test
  SOURCES client_settings_test.cc
  DEPS hpt::pbvs_controller_component hpt::path_store_component
  LABELS component TIMEOUT 60)
target_include_directories(client_settings_component_test PRIVATE "${PROJECT_SOURCE_DIR}/apps/client")
