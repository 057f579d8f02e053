# The ensemble engine (MPI master/worker) and the `fallens` command line on top of everything.
get_filename_component(_fallens_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)

add_library(fallens_ensemble STATIC ${_fallens_root}/src/ensemble_runner.cpp ${_fallens_root}/src/background_writer.cpp)
target_link_libraries(fallens_ensemble
  PUBLIC fallens_config fallens_measurements fallens_run_io fallens_summary MPI::MPI_CXX Threads::Threads
  PRIVATE fallens_warnings)
target_compile_definitions(fallens_ensemble PRIVATE FALLENS_VERSION="${PROJECT_VERSION}")

add_executable(fallens ${_fallens_root}/src/main.cpp)
target_link_libraries(fallens PRIVATE fallens_ensemble CLI11::CLI11 fallens_warnings)
target_compile_definitions(fallens PRIVATE FALLENS_VERSION="${PROJECT_VERSION}")

# Rank 0's checkpoints, written off its MPI loop: order, failure, a bounded wait.
fallens_add_test(test_background_writer SOURCES tests/test_background_writer.cpp LIBS fallens_ensemble LABELS unit)

if(BUILD_TESTING)
  # The ensemble under mpirun: rank-count independence, resume after SIGKILL, failing runs,
  # SIGTERM, unwritable output, plan and bad input.
  add_test(NAME ensemble_mpi
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/ensemble/test_ensemble.sh $<TARGET_FILE:fallens>
            ${PROJECT_SOURCE_DIR}/tests/data/ensemble-tiny.yaml)
  set_tests_properties(ensemble_mpi PROPERTIES LABELS mpi TIMEOUT 900 RUN_SERIAL TRUE)
endif()

if(BUILD_TESTING)
  # The paper's claims, small and fast (docs/validation.md has the full ensembles).
  add_test(NAME validation_small
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/validation/test_validation.py
            $<TARGET_FILE:fallens> ${PROJECT_SOURCE_DIR}/tests/validation/validation-small.yaml
            ${CMAKE_CURRENT_BINARY_DIR}/validation-small)
  set_tests_properties(validation_small PROPERTIES LABELS validation TIMEOUT 600 RUN_SERIAL TRUE)
endif()

if(BUILD_TESTING)
  # The command line from outside: bad-input messages and exit codes, a small run, and
  # tools/compare_runs.py on run files.
  # An MPI that grants no threads, preloaded to see fallens refuse it (Open MPI always grants them).
  add_library(mpi_thread_single MODULE ${PROJECT_SOURCE_DIR}/tests/cli/mpi_thread_single.c)
  target_link_libraries(mpi_thread_single PRIVATE MPI::MPI_C)
  add_test(NAME cli_run COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cli/test_cli.sh $<TARGET_FILE:fallens>
                                ${FALLENS_PYTHON} ${PROJECT_SOURCE_DIR}/tools/compare_runs.py
                                $<TARGET_FILE:mpi_thread_single>)
  set_tests_properties(cli_run PROPERTIES LABELS integration TIMEOUT 120)
endif()
unset(_fallens_root)
