# hpt_demo: the live teaching session end to end (robot emulator, server, world, client) and its report.
hpt_add_app(NAME demo SOURCES main.cc monitor.cc report.cc plot.cc ../launch/launcher.cc
  DEPS hpt::sim_world hpt::path_store hpt::puma_alter hpt::psvs_grabber hpt::blob_extractor hpt::triangulator hpt::tob_tracker
       hpt::pbvs_controller hpt::path_store_component hpt::framework hpt::host CLI11::CLI11 opencv_imgproc opencv_imgcodecs)
target_include_directories(hpt_demo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/apps/client
  ${PROJECT_SOURCE_DIR}/apps/launch)
target_compile_definitions(hpt_demo PRIVATE HPT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
