# hpt_world: the simulated world (virtual operator, ground truth, camera trigger).
hpt_add_app(NAME world SOURCES main.cc
  DEPS hpt::sim_world hpt::pbvs_controller hpt::path_store_component hpt::psvs_grabber hpt::triangulator hpt::tob_tracker
       hpt::blob_extractor hpt::framework hpt::cli)
target_include_directories(hpt_world PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/apps/client)
