hpt_add_benchmark(NAME calib_zhang_bench SOURCES zhang_bench.cc
  DEPS hpt::calib_camera hpt::calib_synthetic opencv_calib3d)
hpt_add_benchmark(NAME calib_hand_eye_bench SOURCES hand_eye_bench.cc
  DEPS hpt::calib_hand_eye hpt::calib_synthetic)
