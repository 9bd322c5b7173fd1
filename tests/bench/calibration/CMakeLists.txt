hpt_add_benchmark(NAME calib_zhang_bench SOURCES zhang_bench.cc
  DEPS hpt::calib_camera hpt::calib_synthetic opencv_calib3d)
