# Installs peptflow into a scratch prefix, then configures, builds and runs a tiny consumer
# project that finds it with find_package(peptflow) - the way a user's project would.
add_test(NAME package:find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DPEPTFLOW_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE=${PROJECT_SOURCE_DIR}/tests/package/consumer
    -DWORK_DIR=${PROJECT_BINARY_DIR}/package_test
    -DGENERATOR=${CMAKE_GENERATOR}
    -DSAMPLE=${PROJECT_SOURCE_DIR}/data-samples/birmingham/sample_2p_static.csv
    "-DPYTHON=${PEPTFLOW_PYTHON_EXECUTABLE}" "-DPYTHON_INSTALL_DIR=${PEPTFLOW_PYTHON_INSTALL_DIR}"
    -P ${PROJECT_SOURCE_DIR}/tests/package/run_package_test.cmake)
set_tests_properties(package:find_package_consumer PROPERTIES TIMEOUT 600)

# The Debian package (cmake/packaging.cmake): cpack, unpack, use (tests/package/debian_test.sh).
# Needs dpkg-deb, dpkg-shlibdeps and file (dpkg-dev, file: scripts/install-deps.sh).
if(PEPTFLOW_BUILD_APPS)
  add_test(NAME package:debian
    COMMAND ${CMAKE_CURRENT_LIST_DIR}/debian_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
            ${CMAKE_GENERATOR} "${PEPTFLOW_PYTHON_EXECUTABLE}")
  set_tests_properties(package:debian PROPERTIES TIMEOUT 600)
endif()
