# hpt::testing: assertions, fixture locations and DDS test-domain helpers shared by every suite.
hpt_add_library(NAME testing SOURCES src/env.cc src/process.cc src/component_harness.cc src/netns.cc PUBLIC_DEPS GTest::gtest Eigen3::Eigen hpt::framework)
target_compile_definitions(hpt_testing PRIVATE
  HPT_TESTING_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HPT_TESTING_BINARY_DIR="${CMAKE_BINARY_DIR}")
