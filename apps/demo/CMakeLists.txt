# hpt_demo: the live teaching session end to end (robot emulator, server, world, client) and its report.
# The report (analysis, tables, plots) is a library of its own so that tests/unit/demo can test it.
hpt_add_library(NAME demo_report SOURCES report.cc plot.cc INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS hpt::path_store hpt::framework hpt::host
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
hpt_add_app(NAME demo SOURCES main.cc monitor.cc ../launch/launcher.cc ../path_tool/path_job.cc
  DEPS hpt::demo_report hpt::sim_world hpt::path_store hpt::puma_alter hpt::psvs_grabber hpt::blob_extractor hpt::triangulator hpt::tob_tracker
       hpt::pbvs_controller hpt::path_store_component hpt::framework hpt::cli hpt::console_lib hpt::seam)
target_include_directories(hpt_demo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/apps/client
  ${PROJECT_SOURCE_DIR}/apps/path_tool
  ${PROJECT_SOURCE_DIR}/apps/launch)
target_compile_definitions(hpt_demo PRIVATE HPT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
                                            HPT_CONSOLE_WEB_ROOT="${PROJECT_SOURCE_DIR}/apps/console/web")
