# One run in HDF5: the run group and the single-run H5MD file (src/run_io.cpp), the run plotter
# (tools/plot_run.py) and their tests. Paths are taken from this file's location. Needs the
# targets fallens_h5, fallens_engine and fallens_warnings and the function fallens_add_test.
get_filename_component(_fallens_run_io_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)

add_library(fallens_run_io STATIC ${_fallens_run_io_root}/src/run_io.cpp)
add_library(fallens::run_io ALIAS fallens_run_io)
target_include_directories(fallens_run_io PUBLIC
  $<BUILD_INTERFACE:${_fallens_run_io_root}/include>)
target_link_libraries(fallens_run_io PUBLIC fallens_h5 fallens_engine PRIVATE fallens_warnings)
# The program version written to /h5md/creator/version of every run file.
target_compile_definitions(fallens_run_io PRIVATE FALLENS_VERSION="${PROJECT_VERSION}")

# The python tools need h5py, numpy and matplotlib, which the system python has (Debian packages
# python3-h5py, python3-matplotlib); a python from PATH (pyenv, venv) may lack them.
set(FALLENS_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with h5py, numpy and matplotlib")

fallens_add_test(test_run_io
  SOURCES ${_fallens_run_io_root}/tests/test_run_io.cpp
  LIBS fallens_run_io LABELS unit)

if(BUILD_TESTING)
  # Writes a synthetic run file with every measurement (or, with --minimal, none) for the python
  # test, which checks it with h5py and draws it with tools/plot_run.py.
  add_executable(make_sample_run_file ${_fallens_run_io_root}/tests/make_sample_run_file.cpp)
  target_include_directories(make_sample_run_file PRIVATE ${_fallens_run_io_root}/tests)
  target_link_libraries(make_sample_run_file PRIVATE fallens_run_io fallens_warnings)
  add_test(NAME test_plot_run
    COMMAND ${FALLENS_PYTHON} ${_fallens_run_io_root}/tests/test_plot_run.py
            $<TARGET_FILE:make_sample_run_file> ${_fallens_run_io_root}/tools/plot_run.py)
  # 77: h5py or matplotlib missing, reported as skipped rather than passed.
  set_tests_properties(test_plot_run PROPERTIES LABELS integration SKIP_RETURN_CODE 77 TIMEOUT 300)
  # Every python tool given user errors: one-line messages, exit 2, no partial output.
  add_test(NAME test_tools
    COMMAND ${FALLENS_PYTHON} ${_fallens_run_io_root}/tests/test_tools.py
            $<TARGET_FILE:make_sample_run_file> ${_fallens_run_io_root}/tools)
  # About 30 s on a quiet machine; each case starts python and matplotlib afresh, and beside a
  # build on both cores it has taken over 180 s: the timeouts leave room for that.
  set_tests_properties(test_tools PROPERTIES LABELS integration SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

unset(_fallens_run_io_root)
