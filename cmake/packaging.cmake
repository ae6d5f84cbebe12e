# The Debian package, made by CPack from the same install rules as `cmake --install`:
#
#   cmake --build build && cpack --config build/CPackConfig.cmake -B build/package
#
# gives build/package/peptflow_VERSION_ARCH.deb with the CLI (/usr/bin/peptflow), the
# library and its headers, the CMake package (find_package(peptflow)), the C interface and
# the Python module (/usr/lib/python3/dist-packages/peptflow, where Debian's python3 looks).
# Run-time dependencies come from dpkg-shlibdeps (dpkg-dev) on the binaries; the Python
# module adds python3 and python3-numpy. What a program built against the headers and the
# CMake package needs (Eigen's headers, the -dev packages find_dependency() looks for) is
# Recommends. tests/package/debian_test.sh builds it, unpacks it and uses it.

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME peptflow)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY ${PROJECT_DESCRIPTION})
set(CPACK_PACKAGE_VENDOR "peptflow developers")
set(CPACK_PACKAGE_CONTACT "peptflow developers <peptflow@localhost>")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)

# Everything of a plain install except its copy of the Python package (installed by
# PEPTFLOW_PYTHON_INSTALL_DIR for this machine's python3, e.g. under /usr/local), plus the
# Debian-placed copy (component "deb", apps/python/CMakeLists.txt).
set(CPACK_INSTALL_CMAKE_PROJECTS "${PROJECT_BINARY_DIR};peptflow;Unspecified;/")
if(TARGET peptflow_python)
  list(APPEND CPACK_INSTALL_CMAKE_PROJECTS "${PROJECT_BINARY_DIR};peptflow;deb;/")
endif()

set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # peptflow_VERSION_ARCH.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "PEPT in tumbling mills: reconstruction, tracking, Eulerian fields and mill power.\n\
Reads positron-camera recordings (ADAC Forte, Birmingham, CSV, HDF5) and DEM dumps,\n\
reconstructs tracer locations, tracks them and computes a mill's power draw per size class\n\
against its torque log. The command peptflow, the C++ library with its headers and CMake\n\
package, the C interface libpeptflow_c and the Python module peptflow.")
if(TARGET peptflow_python)
  # The module is compiled for this minor version of Python.
  string(REPLACE "." ";" _pf_py "${PEPTFLOW_PYTHON_VERSION}")
  list(GET _pf_py 0 _pf_py_major)
  list(GET _pf_py 1 _pf_py_minor)
  math(EXPR _pf_py_next "${_pf_py_minor} + 1")
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3 (>= ${PEPTFLOW_PYTHON_VERSION}), \
python3 (<< ${_pf_py_major}.${_pf_py_next}), python3-numpy")
endif()
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS
    "cmake, libeigen3-dev, libhdf5-dev, libfmt-dev, libboost-program-options-dev")

include(CPack)
