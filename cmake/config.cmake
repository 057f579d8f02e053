# Configuration edge: scene and ensemble YAML files parsed once into validated plain structs
# (fallens::Scene, fallens::EnsemblePlan). yaml-cpp stays PRIVATE: no public header names it.
# Paths come from this file's location, so the fragment builds from any including project.
get_filename_component(_fallens_config_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)

add_library(fallens_config STATIC
  ${_fallens_config_root}/src/yaml_reader.cpp
  ${_fallens_config_root}/src/scene_yaml.cpp
  ${_fallens_config_root}/src/ensemble_plan.cpp
)
add_library(fallens::config ALIAS fallens_config)
target_include_directories(fallens_config PUBLIC
  $<BUILD_INTERFACE:${_fallens_config_root}/include>)
target_link_libraries(fallens_config PUBLIC fallens_engine PRIVATE yaml-cpp fallens_warnings)
# The version is part of an ensemble's fingerprint (EnsemblePlan::fingerprint).
target_compile_definitions(fallens_config PRIVATE FALLENS_VERSION="${PROJECT_VERSION}")

# yaml-cpp too: its own number decoding is the oracle of the scene's.
fallens_add_test(test_scene_yaml
  SOURCES ${_fallens_config_root}/tests/test_scene_yaml.cpp
  LIBS fallens_config yaml-cpp LABELS unit)
fallens_add_test(test_ensemble_plan
  SOURCES ${_fallens_config_root}/tests/test_ensemble_plan.cpp
  LIBS fallens_config LABELS unit)
# Mutants of the shipped files, parsed: accepted, or refused with a named ConfigError.
fallens_add_test(test_fuzz_config
  SOURCES ${_fallens_config_root}/tests/test_fuzz_config.cpp
  LIBS fallens_config LABELS stress)
# The tests load the shipped scenes/, ensembles/ and tests/data/ files from the source tree.
foreach(_t test_scene_yaml test_ensemble_plan test_fuzz_config)
  if(TARGET ${_t})
    target_compile_definitions(${_t} PRIVATE FALLENS_SOURCE_DIR="${_fallens_config_root}"
                                              FALLENS_VERSION="${PROJECT_VERSION}")
  endif()
endforeach()

unset(_t)
unset(_fallens_config_root)
