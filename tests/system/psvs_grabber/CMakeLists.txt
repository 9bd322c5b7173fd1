# The GigE Vision source against Aravis's simulated camera (arv-fake-gv-camera-0.8, Debian's
# aravis-tools) over 127.0.0.1: each test starts the simulator on interface lo under `timeout`
# (a bounded run) and stops it at its end. The simulator's GVCP port 3956 on 127.0.0.1 is one per
# machine, so the tests take a file lock around it (parallel CTest runs, other build trees). The
# camera paces frames by the wall clock (the tests assert counts, order and stamp bounds only), so
# they wait more than they compute: they run with the real-time tests, beside the build.
if(NOT TARGET hpt_aravis_dep)
  message(STATUS "psvs_grabber: no Aravis, gige_vision_system_test not built")
  return()
endif()
find_program(HPT_ARV_FAKE_GV_CAMERA arv-fake-gv-camera-0.8)
find_program(HPT_TIMEOUT_PROGRAM timeout)
if(NOT HPT_ARV_FAKE_GV_CAMERA OR NOT HPT_TIMEOUT_PROGRAM)
  message(STATUS "psvs_grabber: arv-fake-gv-camera-0.8 (Debian: aravis-tools) or timeout not found, "
                 "gige_vision_system_test not built")
  return()
endif()
hpt_add_test(NAME gige_vision_system_test
  SOURCES gige_vision_system_test.cc
  DEPS hpt::psvs_grabber_component
  REALTIME
  TIMEOUT 120)
target_compile_definitions(gige_vision_system_test PRIVATE
  HPT_ARV_FAKE_GV_CAMERA="${HPT_ARV_FAKE_GV_CAMERA}" HPT_TIMEOUT_PROGRAM="${HPT_TIMEOUT_PROGRAM}")
