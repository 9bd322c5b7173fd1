# The blob stage against an OpenCV baseline on the same frames (not a test).
hpt_add_benchmark(NAME bench_vision_blob
  SOURCES vision_blob_bench.cc
  DEPS hpt::blob_extractor hpt::testing opencv_core opencv_imgproc opencv_imgcodecs)
