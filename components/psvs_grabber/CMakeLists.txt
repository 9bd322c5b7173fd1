# hpt::psvs_grabber: image sources for the vision chain. The algorithm layer: the complex-image
# twin (synthetic PSVS renderer) and the recorded / live sources (image folder, video file, V4L2,
# GigE Vision through Aravis).
#
# Aravis (Debian libaravis-dev 0.8, a GLib / GObject library) is optional: HPT_WITH_ARAVIS=OFF, or
# Aravis absent, builds the GigE Vision source as a stub that says so when opened. Debian's
# aravis-0.8.pc lists libusb-1.0 among its private requirements, so pkg-config refuses it while
# libusb-1.0-0-dev is missing; the library and header are then found directly, next to GLib's
# own pkg-config entries.
option(HPT_WITH_ARAVIS "Build the GigE Vision camera source (Aravis 0.8)" ON)
set(HPT_HAVE_ARAVIS OFF)
if(HPT_WITH_ARAVIS)
  find_package(PkgConfig QUIET)
  if(PKG_CONFIG_FOUND)
    # Include directories and libraries only: GLib's -pthread compile flag would invalidate the
    # shared precompiled header (it defines _REENTRANT); threads come with Threads::Threads.
    find_package(Threads REQUIRED)
    pkg_check_modules(HPT_ARAVIS QUIET aravis-0.8)
    if(HPT_ARAVIS_FOUND)
      add_library(hpt_aravis_dep INTERFACE)
      target_include_directories(hpt_aravis_dep SYSTEM INTERFACE ${HPT_ARAVIS_INCLUDE_DIRS})
      target_link_libraries(hpt_aravis_dep INTERFACE ${HPT_ARAVIS_LINK_LIBRARIES} Threads::Threads)
      set(HPT_HAVE_ARAVIS ON)
      message(STATUS "psvs_grabber: Aravis ${HPT_ARAVIS_VERSION} found (pkg-config aravis-0.8): GigE Vision source built")
    else()
      pkg_check_modules(HPT_GLIB QUIET glib-2.0 gobject-2.0 gio-2.0)
      find_path(HPT_ARAVIS_INCLUDE_DIR arv.h PATH_SUFFIXES aravis-0.8)
      find_library(HPT_ARAVIS_LIBRARY aravis-0.8)
      if(HPT_GLIB_FOUND AND HPT_ARAVIS_INCLUDE_DIR AND HPT_ARAVIS_LIBRARY)
        add_library(hpt_aravis_dep INTERFACE)
        target_include_directories(hpt_aravis_dep SYSTEM INTERFACE "${HPT_ARAVIS_INCLUDE_DIR}" ${HPT_GLIB_INCLUDE_DIRS})
        target_link_libraries(hpt_aravis_dep INTERFACE "${HPT_ARAVIS_LIBRARY}" ${HPT_GLIB_LINK_LIBRARIES} Threads::Threads)
        set(HPT_HAVE_ARAVIS ON)
        message(STATUS "psvs_grabber: Aravis found (${HPT_ARAVIS_LIBRARY}; pkg-config refused aravis-0.8, "
                       "install libusb-1.0-0-dev for it): GigE Vision source built")
      endif()
    endif()
  endif()
  if(NOT HPT_HAVE_ARAVIS)
    message(STATUS "psvs_grabber: Aravis 0.8 not found (Debian: libaravis-dev): the GigE Vision source is a "
                   "stub that reports it is missing, and its tests against the simulated camera are skipped")
  endif()
else()
  message(STATUS "psvs_grabber: HPT_WITH_ARAVIS=OFF: the GigE Vision source is a stub that reports it is missing")
endif()

# The tests look for the target hpt_aravis_dep to know whether this build has Aravis.
set(_grabber_sources src/camera_timing.cc src/complex_image_twin.cc src/frame_source.cc src/device_clock.cc src/gige_vision_config.cc)
set(_grabber_aravis)
if(HPT_HAVE_ARAVIS)
  list(APPEND _grabber_sources src/gige_vision_source_aravis.cc)
  set(_grabber_aravis hpt_aravis_dep)
else()
  list(APPEND _grabber_sources src/gige_vision_source_absent.cc)
endif()
hpt_add_library(NAME psvs_grabber
  SOURCES ${_grabber_sources}
  PUBLIC_DEPS hpt::core hpt::vision_models opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_videoio ${_grabber_aravis})
# Its DDS shell.
hpt_add_component(NAME psvs_grabber_component
  SOURCES src/psvs_grabber_component.cc
  PUBLIC_DEPS hpt::psvs_grabber)
