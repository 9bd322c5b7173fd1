# Target helpers for HumanPT. Every library, component, app and test is declared through one of
# these functions, so that warnings, the C++ standard, include layout and aliases are the same
# everywhere, and a misspelt argument fails at configure time.

include_guard(GLOBAL)
include(GoogleTest OPTIONAL)

# The project's warning set, linked PRIVATE into every target (never a global flag).
add_library(hpt_warnings INTERFACE)
target_compile_options(hpt_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wnon-virtual-dtor -Woverloaded-virtual)
add_library(hpt::warnings ALIAS hpt_warnings)

# Executables link with lld where it is installed (about a sixth of ld.bfd's CPU time for the
# tests' large static links); HPT_LINKER=bfd|gold|lld chooses, "default" keeps the compiler's own.
find_program(HPT_LLD ld.lld)
if(HPT_LLD)
  set(_hpt_default_linker lld)
else()
  set(_hpt_default_linker default)
endif()
set(HPT_LINKER "${_hpt_default_linker}" CACHE STRING "Linker for executables: default, bfd, gold or lld")
set_property(CACHE HPT_LINKER PROPERTY STRINGS default bfd gold lld)
add_library(hpt_link_options INTERFACE)
if(NOT HPT_LINKER STREQUAL "default")
  target_link_options(hpt_link_options INTERFACE -fuse-ld=${HPT_LINKER})
endif()

# Unity builds: each target's sources are compiled together, a batch of them in one translation
# unit, so the headers, the template instantiations and the inline code they share are parsed and
# generated once per batch instead of once per file (the MCAP library's 11 units: 33 s of CPU one
# by one, 12 s as one unit). Editing one file recompiles its batch: HPT_UNITY_BUILD=OFF gives a
# developer the one-file-per-unit build.
option(HPT_UNITY_BUILD "Compile each target's sources in batches (CMake unity builds)" ON)
set(HPT_UNITY_BATCH_SIZE 8 CACHE STRING "Sources per unity translation unit")
set(CMAKE_UNITY_BUILD ${HPT_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE ${HPT_UNITY_BATCH_SIZE})

# The code under test is the libraries', built with the build type's optimisation; a test's own
# translation units (fixtures, expectations, GoogleTest's macros) are glue and compile at -O1 in
# optimised builds, which takes about a quarter less time than -O2/-O3 and runs as fast where it
# matters (inside the libraries).
set(HPT_TEST_OPTIMIZATION "-O1" CACHE STRING "Optimisation of the tests' own sources in Release builds")

function(_hpt_fail_on_unparsed prefix)
  if(${prefix}_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "unknown arguments: ${${prefix}_UNPARSED_ARGUMENTS}")
  endif()
endfunction()

# hpt_add_library(NAME <name> SOURCES <files...> [PUBLIC_DEPS ...] [PRIVATE_DEPS ...] [INCLUDE_DIR <dir>]
#                 [NO_PCH])
# Creates target hpt_<name> with alias hpt::<name>. Public headers live in <dir>/include/hpt/<name>/
# (INCLUDE_DIR defaults to ${CMAKE_CURRENT_SOURCE_DIR}/include). NO_PCH: the target's flags differ
# from the shared precompiled header's (the fuzz preset's instrumented copies).
function(hpt_add_library)
  cmake_parse_arguments(ARG "NO_PCH" "NAME;INCLUDE_DIR" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  _hpt_fail_on_unparsed(ARG)
  if(NOT ARG_NAME OR NOT ARG_SOURCES)
    message(FATAL_ERROR "hpt_add_library needs NAME and SOURCES")
  endif()
  if(NOT ARG_INCLUDE_DIR)
    set(ARG_INCLUDE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/include")
  endif()
  add_library(hpt_${ARG_NAME} STATIC ${ARG_SOURCES})
  add_library(hpt::${ARG_NAME} ALIAS hpt_${ARG_NAME})
  target_include_directories(hpt_${ARG_NAME} PUBLIC "${ARG_INCLUDE_DIR}")
  target_compile_features(hpt_${ARG_NAME} PUBLIC cxx_std_20)
  set_target_properties(hpt_${ARG_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_EXTENSIONS OFF)
  target_link_libraries(hpt_${ARG_NAME} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE hpt::warnings ${ARG_PRIVATE_DEPS})
  if(NOT ARG_NO_PCH)
    _hpt_use_pch(hpt_${ARG_NAME} library)
  endif()
endfunction()

# hpt_add_component(NAME ...): a component library (algorithm + config + DDS shell). Same arguments
# as hpt_add_library; it always links hpt::framework publicly.
function(hpt_add_component)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  _hpt_fail_on_unparsed(ARG)
  hpt_add_library(NAME ${ARG_NAME} SOURCES ${ARG_SOURCES}
    PUBLIC_DEPS hpt::framework ${ARG_PUBLIC_DEPS} PRIVATE_DEPS ${ARG_PRIVATE_DEPS})
endfunction()

# hpt_add_app(NAME <name> SOURCES <files...> [DEPS ...]): an executable named hpt_<name>, placed in
# ${CMAKE_BINARY_DIR}/bin.
function(hpt_add_app)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  _hpt_fail_on_unparsed(ARG)
  add_executable(hpt_${ARG_NAME} ${ARG_SOURCES})
  target_compile_features(hpt_${ARG_NAME} PRIVATE cxx_std_20)
  set_target_properties(hpt_${ARG_NAME} PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin" CXX_EXTENSIONS OFF)
  target_link_libraries(hpt_${ARG_NAME} PRIVATE hpt::warnings hpt_link_options ${ARG_DEPS})
  _hpt_use_pch(hpt_${ARG_NAME} app)
endfunction()

# Precompiled headers. Eigen's Core alone takes about 2 s to parse, and most translation units
# include it through the core's poses (and yaml-cpp and the standard library through its
# configuration archives, OpenCV's core through the image types), so three shared headers are
# built once each: one for the
# libraries (position-independent), one for the apps and benchmarks, one for the tests (with
# GoogleTest and GoogleMock, at the tests' optimisation). A target reusing one must compile with
# its flags; -Winvalid-pch makes a mismatch a warning, which the warning-free build forbids.
# HPT_PCH=OFF compiles every unit from its own headers.
option(HPT_PCH "Share precompiled headers among the libraries, the apps and the tests" ON)
set(_hpt_pch_common <Eigen/Core> <Eigen/Geometry> <yaml-cpp/yaml.h> <opencv2/core.hpp>
  <algorithm> <array> <atomic> <chrono> <cmath> <cstdint> <cstdio> <cstring> <filesystem>
  <functional> <map> <memory> <mutex> <optional> <span> <sstream> <string> <string_view> <thread>
  <vector>)

# _hpt_pch_target(<kind>): creates hpt_<kind>_pch (kind: library, app, test) once.
function(_hpt_pch_target kind)
  if(TARGET hpt_${kind}_pch)
    return()
  endif()
  set(src "${CMAKE_BINARY_DIR}/hpt_${kind}_pch.cc")
  if(NOT EXISTS "${src}")
    file(WRITE "${src}" "// The translation unit that builds the ${kind}s' shared precompiled header.\n")
  endif()
  add_library(hpt_${kind}_pch STATIC "${src}")
  target_link_libraries(hpt_${kind}_pch PRIVATE hpt::warnings Eigen3::Eigen)
  target_include_directories(hpt_${kind}_pch SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_features(hpt_${kind}_pch PRIVATE cxx_std_20)
  target_compile_options(hpt_${kind}_pch PRIVATE -Winvalid-pch)
  set(headers ${_hpt_pch_common})
  if(kind STREQUAL "library")
    set_target_properties(hpt_${kind}_pch PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_EXTENSIONS OFF)
  elseif(kind STREQUAL "app")
    set_target_properties(hpt_${kind}_pch PROPERTIES CXX_EXTENSIONS OFF)
  else()
    target_link_libraries(hpt_${kind}_pch PRIVATE GTest::gtest GTest::gmock)
    target_compile_options(hpt_${kind}_pch PRIVATE $<$<CONFIG:Release>:${HPT_TEST_OPTIMIZATION}>)
    list(PREPEND headers <gtest/gtest.h> <gmock/gmock.h>)
    list(APPEND headers <random>)
  endif()
  target_precompile_headers(hpt_${kind}_pch PRIVATE ${headers})
endfunction()

# _hpt_use_pch(<target> <kind>): <target> reuses the shared header of its kind.
function(_hpt_use_pch target kind)
  if(NOT HPT_PCH)
    return()
  endif()
  _hpt_pch_target(${kind})
  target_link_libraries(${target} PRIVATE Eigen3::Eigen)
  target_include_directories(${target} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_options(${target} PRIVATE -Winvalid-pch)
  target_precompile_headers(${target} REUSE_FROM hpt_${kind}_pch)
endfunction()

# hpt_add_test(NAME <name> SOURCES <files...> [DEPS ...] [LABELS ...] [TIMEOUT <s>] [REALTIME])
# A GoogleTest executable whose tests are discovered into CTest before they run. REALTIME marks
# tests that run in real time (bytes paced on a pseudo-terminal at the line rate, the live demo,
# sessions between network namespaces): they are labelled `realtime` (instead of LABELS), run one
# at a time (a CTest resource lock) and need little CPU: their paced loops run under SCHED_FIFO
# where the machine allows it (as root, as in CI). The target hpt_realtime_tests builds their
# executables (with the apps each declares through add_dependencies), so that tools/hpt test can
# run them while the rest of the tree builds at a low priority. ALONE <gtest filter>: the tests of
# this executable that match run with nothing beside them (RUN_SERIAL, label `alone`; tools/hpt
# test runs them last): a long soak whose bound is a count of late cycles, which a virtual
# machine's neighbours on its vCPUs would inflate.
if(NOT TARGET hpt_realtime_tests)
  add_custom_target(hpt_realtime_tests)
endif()
function(hpt_add_test)
  cmake_parse_arguments(ARG "REALTIME" "NAME;TIMEOUT;ALONE" "SOURCES;DEPS;LABELS" ${ARGN})
  _hpt_fail_on_unparsed(ARG)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_compile_features(${ARG_NAME} PRIVATE cxx_std_20)
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
  target_link_libraries(${ARG_NAME} PRIVATE hpt::warnings hpt_link_options hpt::testing GTest::gtest
    GTest::gmock GTest::gtest_main ${ARG_DEPS})
  target_compile_options(${ARG_NAME} PRIVATE $<$<CONFIG:Release>:${HPT_TEST_OPTIMIZATION}>)
  _hpt_use_pch(${ARG_NAME} test)
  # gtest_discover_tests flattens list-valued properties into separate words (a second label or
  # environment variable would become a property name), so each property here has one value:
  # the test helpers find the trees from compile-time paths (hpt::testing::SourceDir).
  list(LENGTH ARG_LABELS n_labels)
  if(n_labels GREATER 1)
    message(FATAL_ERROR "hpt_add_test(${ARG_NAME}): one label per test executable, got ${ARG_LABELS}")
  endif()
  set(env ENVIRONMENT SKIP_DEFAULT_XML_FILE=1)
  set(props TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}" ${env})
  if(ARG_REALTIME)
    set(props TIMEOUT ${ARG_TIMEOUT} LABELS realtime ${env} RESOURCE_LOCK hpt_realtime COST 1000)
    add_dependencies(hpt_realtime_tests ${ARG_NAME})
  endif()
  if(ARG_ALONE)
    gtest_discover_tests(${ARG_NAME} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60 TEST_FILTER "-${ARG_ALONE}"
      PROPERTIES ${props})
    gtest_discover_tests(${ARG_NAME} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60 TEST_FILTER "${ARG_ALONE}"
      PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS alone ${env} RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${ARG_NAME} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
  endif()
endfunction()

# hpt_add_benchmark(NAME <name> SOURCES <files...> [DEPS ...]): a Google Benchmark program under
# ${CMAKE_BINARY_DIR}/bench. Benchmarks are never registered as tests and are not part of `all`:
# the target hpt_benchmarks builds them (tools/hpt bench, and CI after the tests).
if(HPT_BUILD_BENCHMARKS AND NOT TARGET hpt_benchmarks)
  add_custom_target(hpt_benchmarks)
endif()
function(hpt_add_benchmark)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  _hpt_fail_on_unparsed(ARG)
  if(NOT HPT_BUILD_BENCHMARKS)
    return()
  endif()
  add_executable(${ARG_NAME} EXCLUDE_FROM_ALL ${ARG_SOURCES})
  add_dependencies(hpt_benchmarks ${ARG_NAME})
  target_compile_features(${ARG_NAME} PRIVATE cxx_std_20)
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bench"
    CXX_EXTENSIONS OFF)
  target_link_libraries(${ARG_NAME} PRIVATE hpt::warnings hpt_link_options benchmark::benchmark ${ARG_DEPS})
  _hpt_use_pch(${ARG_NAME} app)
endfunction()

# The sanitizers of the fuzz preset: fuzz targets and the instrumented copies they link.
set(HPT_FUZZ_SANITIZERS address,undefined)

# hpt_add_fuzzer(NAME <name> SOURCES <files...> [DEPS ...]): a libFuzzer target (clang only,
# HPT_BUILD_FUZZERS=ON), built with address and undefined-behaviour sanitizers into
# ${CMAKE_BINARY_DIR}/fuzz. tools/run_fuzzers.sh builds and runs every one for a bounded count.
function(hpt_add_fuzzer)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  _hpt_fail_on_unparsed(ARG)
  if(NOT HPT_BUILD_FUZZERS)
    return()
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_compile_features(${ARG_NAME} PRIVATE cxx_std_20)
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/fuzz")
  target_compile_options(${ARG_NAME} PRIVATE -fsanitize=fuzzer,${HPT_FUZZ_SANITIZERS} -fno-sanitize-recover=all)
  target_link_options(${ARG_NAME} PRIVATE -fsanitize=fuzzer,${HPT_FUZZ_SANITIZERS})
  target_link_libraries(${ARG_NAME} PRIVATE hpt::warnings ${ARG_DEPS})
endfunction()

# hpt_add_fuzzable(NAME <name> SOURCES <files...> [PUBLIC_DEPS ...] [PRIVATE_DEPS ...]
#                  [PRIVATE_INCLUDE_DIRS ...])
# A module's codec sources compiled again with libFuzzer's coverage instrumentation and the
# sanitizers (fuzz preset only; nothing otherwise), so that a fuzz target gets coverage feedback
# from the code it attacks and not only from its entry point. A library as hpt_add_library makes
# it (hpt_<name>_fuzzable, alias hpt::<name>_fuzzable, public headers in
# ${CMAKE_CURRENT_SOURCE_DIR}/include). Link it from hpt_add_fuzzer(... DEPS hpt::<name>_fuzzable).
function(hpt_add_fuzzable)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS;PRIVATE_INCLUDE_DIRS" ${ARGN})
  _hpt_fail_on_unparsed(ARG)
  if(NOT ARG_NAME OR NOT ARG_SOURCES)
    message(FATAL_ERROR "hpt_add_fuzzable needs NAME and SOURCES")
  endif()
  if(NOT HPT_BUILD_FUZZERS)
    return()
  endif()
  hpt_add_library(NAME ${ARG_NAME}_fuzzable SOURCES ${ARG_SOURCES} NO_PCH
    PUBLIC_DEPS ${ARG_PUBLIC_DEPS} PRIVATE_DEPS ${ARG_PRIVATE_DEPS})
  if(ARG_PRIVATE_INCLUDE_DIRS)
    target_include_directories(hpt_${ARG_NAME}_fuzzable PRIVATE ${ARG_PRIVATE_INCLUDE_DIRS})
  endif()
  target_compile_options(hpt_${ARG_NAME}_fuzzable PRIVATE -fsanitize=fuzzer-no-link,${HPT_FUZZ_SANITIZERS})
endfunction()
