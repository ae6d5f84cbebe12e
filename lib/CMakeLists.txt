configure_file(src/core/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)

# Explicit source lists, one per pipeline module.
set(PEPTFLOW_CORE_SOURCES
  src/core/atomic_file.cpp
  src/core/batch.cpp
  src/core/error.cpp
  src/core/options.cpp
  src/core/parallel.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
)
set(PEPTFLOW_IO_SOURCES
  src/io/format.cpp
  src/io/reader.cpp
  src/io/writer.cpp
  src/io/text_source.cpp
  src/io/word_blocks.cpp
  src/io/birmingham.cpp
  src/io/csv.cpp
  src/io/time_series.cpp
)
set(PEPTFLOW_REPORT_SOURCES
  src/report/json.cpp
  src/report/svg.cpp
  src/report/html.cpp
  src/report/headline.cpp
  src/report/cells.cpp
  src/report/vtk.cpp
)
include(src/io/adac/sources.cmake)
include(src/io/track_text/sources.cmake)
include(src/io/gate/sources.cmake)
include(src/io/ecat/sources.cmake)
include(src/io/modular/sources.cmake)
include(src/io/hdf5/sources.cmake)
include(src/io/liggghts/sources.cmake)
include(src/reconstruct/sources.cmake)
include(src/sim/sources.cmake)
include(src/grid/sources.cmake)
include(src/power/sources.cmake)
include(src/config/sources.cmake)
include(src/dem/sources.cmake)
include(src/pipeline/sources.cmake)
include(src/track/sources.cmake)
include(src/reconstruct/multi/sources.cmake)

# One target per module, each seeing (and linking) only the modules below it: modules.cmake
# declares the order, and cmake/PeptflowModules.cmake gives every module an include view
# holding only its own headers and those of the modules it may use, so an upward include
# does not compile (docs/architecture.md). The modules' objects make up the one exported
# library peptflow::peptflow.
set(PEPTFLOW_ALL_SOURCES
  ${PEPTFLOW_CORE_SOURCES}
  ${PEPTFLOW_IO_SOURCES}
  ${PEPTFLOW_RECONSTRUCT_SOURCES}
  ${PEPTFLOW_REPORT_SOURCES}
  ${PEPTFLOW_SIM_SOURCES}
  ${PEPTFLOW_MILL_SOURCES}
  ${PEPTFLOW_TRACK_SOURCES}
  ${PEPTFLOW_MULTI_SOURCES}
  ${PEPTFLOW_DEM_SOURCES}
  ${PEPTFLOW_PIPELINE_SOURCES}
)
include(${PROJECT_SOURCE_DIR}/cmake/PeptflowModules.cmake)
include(modules.cmake)

add_library(peptflow STATIC)
foreach(m IN LISTS PEPTFLOW_MODULES)
  target_sources(peptflow PRIVATE $<TARGET_OBJECTS:peptflow_${m}>)
endforeach()
add_library(peptflow::peptflow ALIAS peptflow)
set_target_properties(peptflow PROPERTIES EXPORT_NAME peptflow VERSION ${PROJECT_VERSION}
                                          LINKER_LANGUAGE CXX)
target_include_directories(peptflow
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Public headers use only the standard library and Eigen; the rest is private.
target_link_libraries(peptflow
  PUBLIC Eigen3::Eigen
  PRIVATE fmt::fmt hdf5::hdf5 Boost::program_options Threads::Threads)

# Installation: headers, library, CMake package peptflow::peptflow.
include(CMakePackageConfigHelpers)
install(DIRECTORY include/peptflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS peptflow EXPORT peptflowTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT peptflowTargets NAMESPACE peptflow::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/peptflow)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/peptflowConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/peptflowConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/peptflow)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/peptflowConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/peptflowConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/peptflowConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/peptflow)
