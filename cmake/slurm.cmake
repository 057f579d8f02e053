# Batch scripts (slurm/) tested end to end against a private single-node Slurm that the test
# starts and stops itself: tests/slurm/test_slurm.sh. Run with `ctest -L slurm`.
# Needs root and the Debian packages slurmctld slurmd slurm-client munge openmpi-bin
# hdf5-tools python3-h5py (scripts/install-deps.sh).
#
# Registered at the end of the including directory (cmake_language(DEFER)), so it does not
# matter whether this file is included before or after the `fallens` target is defined.
function(fallens_add_slurm_test)
  if(BUILD_TESTING AND TARGET fallens)
    add_test(NAME slurm_batch
      COMMAND bash ${PROJECT_SOURCE_DIR}/tests/slurm/test_slurm.sh
              $<TARGET_FILE:fallens> ${PROJECT_SOURCE_DIR}/tests/data/ensemble-tiny.yaml)
    set_tests_properties(slurm_batch PROPERTIES LABELS slurm TIMEOUT 600 RUN_SERIAL TRUE)
    # slurm/submit's argument and ensemble checks against a fake sbatch: no Slurm needed.
    add_test(NAME slurm_submit
      COMMAND bash ${PROJECT_SOURCE_DIR}/tests/slurm/test_submit.sh
              $<TARGET_FILE:fallens> ${PROJECT_SOURCE_DIR}/slurm/submit)
    set_tests_properties(slurm_submit PROPERTIES LABELS integration TIMEOUT 60)
  elseif(BUILD_TESTING)
    message(STATUS "slurm_batch test not registered: there is no target fallens")
  endif()
endfunction()
cmake_language(DEFER CALL fallens_add_slurm_test)
