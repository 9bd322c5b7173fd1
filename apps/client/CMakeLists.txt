# hpt_client: the client PC (grabber twin, blob extractor, triangulator, TOB tracker, PBVS, path store).
hpt_add_app(NAME client SOURCES main.cc vision_stages.cc
  DEPS hpt::sim_world hpt::blob_extractor_component hpt::pbvs_controller_component hpt::path_store_component hpt::psvs_grabber
       hpt::triangulator hpt::tob_tracker hpt::framework CLI11::CLI11)
target_include_directories(hpt_client PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
