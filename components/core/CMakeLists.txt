hpt_add_library(NAME core
  SOURCES src/expected.cc src/pose.cc src/state_vector.cc src/time.cc src/clock_offset.cc src/config.cc
    src/realtime.cc
  PUBLIC_DEPS Eigen3::Eigen yaml-cpp)
