cmake_minimum_required(VERSION 3.20)
project(fallens VERSION 0.5.4 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
option(FALLENS_NATIVE "Tune for the build machine (-march=native)" ON)
option(FALLENS_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer, for the tests (not for speed)" OFF)
if(FALLENS_SANITIZE)
  # Every target, the tests' subprocesses included; undefined behaviour aborts instead of
  # printing and going on, so that a test sees it as a failure.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # the CRC-32 of file seals; HDF5 depends on it too
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)

add_library(fallens_warnings INTERFACE)
target_compile_options(fallens_warnings INTERFACE -Wall -Wextra)

# ---- the engine: pure physics + event loop; no YAML, MPI or HDF5 ----
add_library(fallens_engine
  src/scene.cpp
  src/wall_friction_map.cpp
  src/cell_grid.cpp
  src/initial_state.cpp
  src/engine.cpp
)
add_library(fallens::engine ALIAS fallens_engine)
target_include_directories(fallens_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(fallens_engine SYSTEM PRIVATE ${RANDOM123_INCLUDE_DIR})
target_link_libraries(fallens_engine PRIVATE fallens_warnings)
# sqrt without errno: the predictors never take roots of negative numbers.
target_compile_options(fallens_engine PRIVATE -fno-math-errno)
if(FALLENS_NATIVE)
  target_compile_options(fallens_engine PRIVATE -march=native)
endif()

# Test registration used by every fragment: one GoogleTest executable per test file.
include(CTest)
find_package(GTest REQUIRED)
function(fallens_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT BUILD_TESTING)
    return()
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main fallens_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  add_test(NAME ${name} COMMAND ${name})
  # A physics bug can make a run crawl instead of fail (a spin sign error kept the reference
  # engine test going for 14 minutes): unit tests take seconds, even sanitized, so two minutes
  # is a failure, and the others get fifteen rather than CTest's default of 25.
  if("unit" IN_LIST T_LABELS)
    set(_timeout 120)
  else()
    set(_timeout 900)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${_timeout})
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()

# Each concern owns a fragment: its library target and its tests.
include(cmake/theory.cmake)   # continuum model (paper III) and spectra (FFTW)
include(cmake/config.cmake)   # scene and ensemble YAML -> validated Scene / EnsemblePlan
include(cmake/measurements.cmake)  # observers (paper II C, III) and the run layer
include(cmake/h5.cmake)       # HDF5 file access
include(cmake/summary.cmake)  # ensemble statistics and the /summary group
include(cmake/run_io.cmake)   # one run in HDF5: run groups, H5MD run files, plot_run.py
include(cmake/slurm.cmake)    # batch scripts tested against a real single-node Slurm

include(cmake/cli.cmake)      # ensemble engine (MPI) and the fallens executable

add_executable(fallens-bench bench/bench_engine.cpp)
target_link_libraries(fallens-bench PRIVATE fallens_engine fallens_warnings)

fallens_add_test(test_predictors SOURCES tests/test_predictors.cpp LIBS fallens_engine LABELS unit)
fallens_add_test(test_collision_rule SOURCES tests/test_collision_rule.cpp LIBS fallens_engine LABELS unit)
fallens_add_test(test_engine SOURCES tests/test_engine.cpp LIBS fallens_engine LABELS unit)
fallens_add_test(test_reference_engine SOURCES tests/test_reference_engine.cpp LIBS fallens_engine LABELS unit)
fallens_add_test(test_event_queue SOURCES tests/test_event_queue.cpp LIBS fallens_engine LABELS unit)
fallens_add_test(test_neighbour_lists SOURCES tests/test_neighbour_lists.cpp LIBS fallens_engine LABELS unit)
fallens_add_test(test_pair_search SOURCES tests/test_pair_search.cpp LIBS fallens_engine LABELS unit)
if(FALLENS_NATIVE AND TARGET test_pair_search)
  target_compile_options(test_pair_search PRIVATE -march=native)  # the engine's vector form
endif()
fallens_add_test(test_stress SOURCES tests/test_stress.cpp LIBS fallens_measurements LABELS stress)
fallens_add_test(test_fuzz_scenes SOURCES tests/test_fuzz_scenes.cpp LIBS fallens_config LABELS stress)

# Studies that print figures (not tests): error against run time for t_c, and feature costs.
add_executable(fallens-tc-study bench/bench_tc_study.cpp)
target_link_libraries(fallens-tc-study PRIVATE fallens_measurements fallens_config fallens_warnings)
add_executable(fallens-scene-costs bench/bench_scene_costs.cpp)
target_link_libraries(fallens-scene-costs PRIVATE fallens_measurements fallens_config fallens_warnings)
add_executable(fallens-parse-bench bench/bench_scene_parse.cpp)
target_link_libraries(fallens-parse-bench PRIVATE fallens_config fallens_warnings)
