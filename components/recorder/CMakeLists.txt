# hpt::recorder: the MCAP writer, reader and recovery (no DDS), with the project's IDL embedded so
# that every recording carries its schemas. The record/replay DDS shells live in apps/record and
# apps/replay and use this library.

set(HPT_RECORDER_IDL_FILES common vision robot teach sim system settings)
set(idl_paths "")
foreach(idl IN LISTS HPT_RECORDER_IDL_FILES)
  list(APPEND idl_paths "${HPT_IDL_DIR}/${idl}.idl")
endforeach()
set(embedded "${CMAKE_CURRENT_BINARY_DIR}/gen/idl_sources.cc")
add_custom_command(
  OUTPUT "${embedded}"
  COMMAND "${CMAKE_COMMAND}" "-DFILES=${idl_paths}" "-DOUTPUT=${embedded}"
          -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_idl.cmake"
  DEPENDS ${idl_paths} "${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_idl.cmake"
  COMMENT "Embedding idl/*.idl into hpt::recorder"
  VERBATIM)

set(HPT_RECORDER_SOURCES
  src/crc32.cc src/mcap_format.cc src/records.cc src/mcap_writer.cc src/mcap_reader.cc
  src/mcap_recovery.cc src/idl_schema.cc src/session_recorder.cc src/topic_filter.cc src/player.cc)
list(TRANSFORM HPT_RECORDER_SOURCES PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")

hpt_add_library(NAME recorder
  SOURCES ${HPT_RECORDER_SOURCES} "${embedded}"
  PUBLIC_DEPS hpt::core Threads::Threads
  PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LZ4)
target_include_directories(hpt_recorder PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")

# The reader again (its sources alone), instrumented for libFuzzer (tests/fuzz/CMakeLists.txt:
# fuzz_mcap_reader), so that coverage guidance reaches the parsing code and not only the fuzz
# entry point.
set(HPT_RECORDER_READER_SOURCES src/crc32.cc src/mcap_format.cc src/records.cc src/mcap_reader.cc)
list(TRANSFORM HPT_RECORDER_READER_SOURCES PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")
hpt_add_fuzzable(NAME recorder SOURCES ${HPT_RECORDER_READER_SOURCES}
  PUBLIC_DEPS hpt::core Threads::Threads
  PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LZ4
  PRIVATE_INCLUDE_DIRS "${CMAKE_CURRENT_SOURCE_DIR}/src")

# hpt::recorder_dds: the DDS shells of record and replay (raw endpoints of hpt::framework).
hpt_add_component(NAME recorder_dds
  SOURCES src/dds_recorder.cc src/dds_replayer.cc
  PUBLIC_DEPS hpt::recorder)
