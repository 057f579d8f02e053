# HDF5 file access: RAII wrapper over the HDF5 C API (namespace fallens::h5).
# Included from the top-level CMakeLists.txt, which provides HDF5 (find_package), fallens_warnings
# and fallens_add_test.
add_library(fallens_h5 STATIC ${PROJECT_SOURCE_DIR}/src/h5_file.cpp ${PROJECT_SOURCE_DIR}/src/file_seal.cpp)
add_library(fallens::h5 ALIAS fallens_h5)
target_include_directories(fallens_h5 PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
# SYSTEM: warnings inside HDF5's own headers are not ours to fix.
target_include_directories(fallens_h5 SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(fallens_h5 PUBLIC ${HDF5_C_DEFINITIONS})
target_link_libraries(fallens_h5 PUBLIC ${HDF5_C_LIBRARIES} PRIVATE ZLIB::ZLIB fallens_warnings)

fallens_add_test(test_h5_file
  SOURCES ${PROJECT_SOURCE_DIR}/tests/test_h5_file.cpp
  LIBS fallens_h5
  LABELS unit)

fallens_add_test(test_file_seal
  SOURCES ${PROJECT_SOURCE_DIR}/tests/test_file_seal.cpp
  LIBS fallens_h5
  LABELS unit)
