# hpt_path_tool: export, compare, plot, fit and play back taught path files.
hpt_add_app(NAME path_tool SOURCES main.cc path_job.cc ../demo/plot.cc
  DEPS hpt::path_store_component hpt::path_store hpt::seam hpt::framework hpt::cli opencv_imgproc opencv_imgcodecs)
target_include_directories(hpt_path_tool PRIVATE ${PROJECT_SOURCE_DIR}/apps/demo)
