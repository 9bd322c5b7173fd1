# hpt::psvs_grabber: image sources for the vision chain. The algorithm layer: the complex-image
# twin (synthetic PSVS renderer) and the recorded / live sources (image folder, video file, V4L2).
hpt_add_library(NAME psvs_grabber
  SOURCES src/camera_timing.cc src/complex_image_twin.cc src/frame_source.cc
  PUBLIC_DEPS hpt::core hpt::vision_models opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_videoio)
# Its DDS shell.
hpt_add_component(NAME psvs_grabber_component
  SOURCES src/psvs_grabber_component.cc
  PUBLIC_DEPS hpt::psvs_grabber)
