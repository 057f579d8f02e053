# Measurements (paper II C, III): the observers a scene can ask for and the run layer that
# drives the engine with them into a RunResult. Paths are taken from this file's location, not
# from the including project, so the fragment also builds when included from elsewhere.
get_filename_component(_fallens_measurements_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)

add_library(fallens_measurements STATIC
  ${_fallens_measurements_root}/src/observers/packing_fraction.cpp
  ${_fallens_measurements_root}/src/observers/wall_pressure.cpp
  ${_fallens_measurements_root}/src/observers/pile_top.cpp
  ${_fallens_measurements_root}/src/observers/blocks_and_cracks.cpp
  ${_fallens_measurements_root}/src/observers/energy_balance.cpp
  ${_fallens_measurements_root}/src/observers/snapshot_recorder.cpp
  ${_fallens_measurements_root}/src/run.cpp
)
add_library(fallens::measurements ALIAS fallens_measurements)
target_include_directories(fallens_measurements PUBLIC
  $<BUILD_INTERFACE:${_fallens_measurements_root}/include>)
target_link_libraries(fallens_measurements
  PUBLIC fallens_engine fallens_theory
  PRIVATE fallens_warnings)

foreach(_fallens_test IN ITEMS packing_fraction wall_pressure pile_top blocks_and_cracks
                               energy_balance snapshot_recorder run fall_protocol)
  fallens_add_test(test_${_fallens_test}
    SOURCES ${_fallens_measurements_root}/tests/test_${_fallens_test}.cpp
    LIBS fallens_measurements LABELS unit)
endforeach()

unset(_fallens_test)
unset(_fallens_measurements_root)
