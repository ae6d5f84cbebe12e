# The Python module: peptflow/_core (pybind11) + the pure-Python layer peptflow/__init__.py.
# The package is assembled in ${CMAKE_BINARY_DIR}/python (PYTHONPATH=build/python) and
# installed into <prefix>/${PEPTFLOW_PYTHON_INSTALL_DIR}.
set(PEPTFLOW_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "")
set(PEPTFLOW_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL "")
pybind11_add_module(peptflow_python MODULE module.cpp)
set_target_properties(peptflow_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${PEPTFLOW_PYTHON_DIR}/peptflow)
target_link_libraries(peptflow_python PRIVATE peptflow::peptflow peptflow_warnings)
# The library's own warnings, but pybind11's headers trip -Wshadow/-Wconversion.
target_compile_options(peptflow_python PRIVATE -Wno-shadow -Wno-conversion)
# Copied at build time, so an edit of __init__.py reaches build/python on the next build.
add_custom_command(OUTPUT ${PEPTFLOW_PYTHON_DIR}/peptflow/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/peptflow/__init__.py
          ${PEPTFLOW_PYTHON_DIR}/peptflow/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/peptflow/__init__.py)
target_sources(peptflow_python PRIVATE ${PEPTFLOW_PYTHON_DIR}/peptflow/__init__.py)

if(NOT PEPTFLOW_PYTHON_INSTALL_DIR)
  # e.g. lib/python3/dist-packages on Debian, lib/python3.11/site-packages elsewhere.
  execute_process(COMMAND ${Python_EXECUTABLE} -c
    "import sysconfig; print(sysconfig.get_path('platlib', vars={'platbase': '', 'base': ''}).lstrip('/'))"
    OUTPUT_VARIABLE PEPTFLOW_PYTHON_INSTALL_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
set(PEPTFLOW_PYTHON_INSTALL_DIR ${PEPTFLOW_PYTHON_INSTALL_DIR} CACHE STRING
    "Where `cmake --install` puts the peptflow package, relative to the prefix")
install(TARGETS peptflow_python LIBRARY DESTINATION ${PEPTFLOW_PYTHON_INSTALL_DIR}/peptflow)
install(FILES peptflow/__init__.py DESTINATION ${PEPTFLOW_PYTHON_INSTALL_DIR}/peptflow)
