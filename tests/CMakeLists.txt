# Tests mirror lib/: one Catch2 executable per module, all registered with CTest.
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(peptflow_catch_main STATIC catch_main.cpp)
target_link_libraries(peptflow_catch_main PUBLIC Catch2::Catch2)

# Test data reach the tests as compile definitions (tests never read ../shared).
set(PEPTFLOW_TEST_DEFINITIONS
  PEPTFLOW_DATA_DIR="${PROJECT_SOURCE_DIR}/data-samples"
  PEPTFLOW_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# Every test executable (and the CLI the CLI tests run): what the sanitizer CI builds.
add_custom_target(peptflow_tests)
if(PEPTFLOW_BUILD_APPS)
  add_dependencies(peptflow_tests peptflow_cli)
endif()

function(peptflow_add_test name)
  add_executable(${name} ${ARGN})
  add_dependencies(peptflow_tests ${name})
  target_link_libraries(${name} PRIVATE peptflow::peptflow peptflow_catch_main fmt::fmt
                        hdf5::hdf5 peptflow_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests
                             ${PROJECT_SOURCE_DIR}/lib/src)
  target_compile_definitions(${name} PRIVATE ${PEPTFLOW_TEST_DEFINITIONS})
  catch_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES TIMEOUT 600)
endfunction()

peptflow_add_test(test_core
  core/batch_test.cpp
  core/atomic_file_test.cpp
  core/options_test.cpp
  core/parallel_test.cpp
  core/ordered_producer_test.cpp
)
peptflow_add_test(test_io
  io/birmingham_test.cpp
  io/csv_test.cpp
  io/dispatch_test.cpp
  io/prefetch_test.cpp
  io/text_source_test.cpp
  io/tof_test.cpp
)
include(io/adac/tests.cmake)
include(io/track_text/tests.cmake)
include(io/gate/tests.cmake)
include(io/ecat/tests.cmake)
include(io/modular/tests.cmake)
include(io/hdf5/tests.cmake)
include(io/liggghts/tests.cmake)
include(reconstruct/tests.cmake)
include(sim/tests.cmake)
include(grid/tests.cmake)
include(power/tests.cmake)
include(track/tests.cmake)
include(reconstruct/multi/tests.cmake)
include(robustness/tests.cmake)

if(PEPTFLOW_BUILD_APPS)
  include(cli/CMakeLists.txt)
endif()
include(package/CMakeLists.txt)
peptflow_add_test(test_report
  report/report_test.cpp
  report/vtk_test.cpp
  report/cells_test.cpp
  report/headline_test.cpp
)
peptflow_add_test(test_config config/config_test.cpp)
include(pipeline/tests.cmake)
include(modules/tests.cmake)

# The C interface, from a program compiled as C (tests/capi/).
if(PEPTFLOW_BUILD_APPS)
  add_executable(test_capi capi/capi_test.c)
  set_target_properties(test_capi PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
  target_compile_options(test_capi PRIVATE -Wall -Wextra -Wpedantic -Wconversion -Wno-sign-conversion)
  target_link_libraries(test_capi PRIVATE peptflow_c m)
  add_test(NAME test_capi COMMAND test_capi ${PROJECT_SOURCE_DIR}/data-samples)
  set_tests_properties(test_capi PROPERTIES TIMEOUT 600)
  add_dependencies(peptflow_tests test_capi)
endif()

# The Python module, with pytest (tests/python/), from the build tree.
if(PEPTFLOW_BUILD_APPS AND PEPTFLOW_PYTHON)
  add_test(NAME test_python
    COMMAND ${PEPTFLOW_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(test_python PROPERTIES TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${PEPTFLOW_PYTHON_DIR};PEPTFLOW_DATA_DIR=${PROJECT_SOURCE_DIR}/data-samples;PEPTFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR};PEPTFLOW_CLI=$<TARGET_FILE:peptflow_cli>;PEPTFLOW_C_LIBRARY=$<TARGET_FILE:peptflow_c>;PEPTFLOW_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")
endif()
add_subdirectory(workflow)
