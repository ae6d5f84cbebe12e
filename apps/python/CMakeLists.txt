# The Python module: peptflow/_core (pybind11) + the pure-Python layer peptflow/*.py.
# The package is assembled in ${CMAKE_BINARY_DIR}/python (PYTHONPATH=build/python) and
# installed into <prefix>/${PEPTFLOW_PYTHON_INSTALL_DIR}.
set(PEPTFLOW_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "")
set(PEPTFLOW_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL "")
set(PEPTFLOW_PYTHON_VERSION ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR} CACHE INTERNAL "")
pybind11_add_module(peptflow_python MODULE module.cpp arrays.cpp)
set_target_properties(peptflow_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${PEPTFLOW_PYTHON_DIR}/peptflow)
target_link_libraries(peptflow_python PRIVATE peptflow::peptflow peptflow_warnings)
# The library's own warnings, but pybind11's headers trip -Wshadow/-Wconversion.
target_compile_options(peptflow_python PRIVATE -Wno-shadow -Wno-conversion)
# The pure-Python files, copied at build time, so an edit reaches build/python on the next build.
set(PEPTFLOW_PYTHON_FILES peptflow/__init__.py peptflow/_interop.py peptflow/_notebook.py)
set(PEPTFLOW_PYTHON_SOURCES "")
foreach(file ${PEPTFLOW_PYTHON_FILES})
  add_custom_command(OUTPUT ${PEPTFLOW_PYTHON_DIR}/${file}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${file} ${PEPTFLOW_PYTHON_DIR}/${file}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${file})
  target_sources(peptflow_python PRIVATE ${PEPTFLOW_PYTHON_DIR}/${file})
  list(APPEND PEPTFLOW_PYTHON_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${file})
endforeach()

if(NOT PEPTFLOW_PYTHON_INSTALL_DIR)
  # e.g. lib/python3/dist-packages on Debian, lib/python3.11/site-packages elsewhere.
  execute_process(COMMAND ${Python_EXECUTABLE} -c
    "import sysconfig; print(sysconfig.get_path('platlib', vars={'platbase': '', 'base': ''}).lstrip('/'))"
    OUTPUT_VARIABLE PEPTFLOW_PYTHON_INSTALL_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
set(PEPTFLOW_PYTHON_INSTALL_DIR ${PEPTFLOW_PYTHON_INSTALL_DIR} CACHE STRING
    "Where `cmake --install` puts the peptflow package, relative to the prefix")
install(TARGETS peptflow_python LIBRARY DESTINATION ${PEPTFLOW_PYTHON_INSTALL_DIR}/peptflow
  COMPONENT python)
install(FILES ${PEPTFLOW_PYTHON_SOURCES} DESTINATION ${PEPTFLOW_PYTHON_INSTALL_DIR}/peptflow
  COMPONENT python)

# What a wheel holds (pyproject.toml; the backend runs `cmake --install --component wheel`):
# the package under wheel/platlib, the command under wheel/scripts. Not part of a plain install.
install(TARGETS peptflow_python LIBRARY DESTINATION wheel/platlib/peptflow
  COMPONENT wheel EXCLUDE_FROM_ALL)
install(FILES ${PEPTFLOW_PYTHON_SOURCES} DESTINATION wheel/platlib/peptflow
  COMPONENT wheel EXCLUDE_FROM_ALL)
if(TARGET peptflow_cli)
  install(TARGETS peptflow_cli RUNTIME DESTINATION wheel/scripts COMPONENT wheel EXCLUDE_FROM_ALL)
endif()

# The Debian package (cmake/packaging.cmake) puts the package where Debian's python3 looks
# (/usr/lib/python3/dist-packages), whatever PEPTFLOW_PYTHON_INSTALL_DIR says for a plain
# install; cpack installs this component instead of "python".
install(TARGETS peptflow_python LIBRARY DESTINATION lib/python3/dist-packages/peptflow
  COMPONENT deb EXCLUDE_FROM_ALL)
install(FILES ${PEPTFLOW_PYTHON_SOURCES} DESTINATION lib/python3/dist-packages/peptflow
  COMPONENT deb EXCLUDE_FROM_ALL)
