# libpeptflow_c.so: the C interface (peptflow.h) for C, MATLAB loadlibrary and ctypes. The
# static peptflow library is linked in; only the pf_* functions are exported.
add_library(peptflow_c SHARED peptflow_c.cpp peptflow.h)
target_include_directories(peptflow_c PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(peptflow_c PRIVATE peptflow::peptflow peptflow_warnings)
set_target_properties(peptflow_c PROPERTIES
  C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  PUBLIC_HEADER peptflow.h)
# Keep the symbols of the static libraries (peptflow, fmt, ...) out of the export table.
target_link_options(peptflow_c PRIVATE "LINKER:--exclude-libs,ALL")
install(TARGETS peptflow_c
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  PUBLIC_HEADER DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
