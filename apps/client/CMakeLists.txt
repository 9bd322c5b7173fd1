# hpt_client: the client PC, composed of the library components (grabber, blob extractor,
# triangulator, TOB tracker, PBVS, path store) in one process; the app adds the session's phases.
hpt_add_app(NAME client SOURCES main.cc
  DEPS hpt::sim_world hpt::psvs_grabber_component hpt::blob_extractor_component
       hpt::tob_tracker_component hpt::pbvs_controller_component hpt::path_store_component hpt::framework hpt::cli)
target_include_directories(hpt_client PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
