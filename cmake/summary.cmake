# Ensemble statistics (per-point means, crack histograms, averaged pressure spectra, the
# aspect-ratio fit) and their HDF5 /summary group. Paths are taken from this file's location so
# the fragment also builds when included from a scratch project outside the tree.
get_filename_component(_fallens_summary_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)

add_library(fallens_summary STATIC
  ${_fallens_summary_root}/src/ensemble_summary.cpp
  ${_fallens_summary_root}/src/summary_io.cpp
)
add_library(fallens::summary ALIAS fallens_summary)
target_include_directories(fallens_summary PUBLIC
  $<BUILD_INTERFACE:${_fallens_summary_root}/include>)
# Public headers use ExpFit (theory) and h5::Group (h5), through which all HDF5 access goes.
target_link_libraries(fallens_summary PUBLIC fallens_theory fallens_h5 PRIVATE fallens_warnings)

fallens_add_test(test_ensemble_summary
  SOURCES ${_fallens_summary_root}/tests/test_ensemble_summary.cpp
  LIBS fallens_summary LABELS unit)

unset(_fallens_summary_root)
