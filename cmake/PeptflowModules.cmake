# peptflow_module(NAME [DEPS module...] [LIBS external-target...]): the OBJECT library peptflow_NAME of the sources in
# PEPTFLOW_ALL_SOURCES under src/NAME/ (core also gets the generated version.cpp).
#
# Its include path is an include view, views/NAME/peptflow/, holding links to the public
# headers of NAME and of the modules it may use (DEPS, with their own DEPS: the closure), and
# views/NAME/src/NAME/ to its own private headers; lib/include itself is not on the path.
# A source or public header of NAME that includes a header of a module above it (or of no
# declared dependency) therefore fails to compile: "peptflow/pipeline/...: No such file".
# Modules must be declared bottom to top (DEPS must already exist).
set(PEPTFLOW_MODULES "")
set(PEPTFLOW_VIEWS_DIR ${CMAKE_CURRENT_BINARY_DIR}/views)

function(peptflow_module name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "DEPS;LIBS")
  set(closure ${name})
  foreach(d IN LISTS arg_DEPS)
    if(NOT TARGET peptflow_${d})
      message(FATAL_ERROR "module ${name}: dependency '${d}' is not declared before it")
    endif()
    list(APPEND closure ${PEPTFLOW_CLOSURE_${d}})
  endforeach()
  list(REMOVE_DUPLICATES closure)
  list(SORT closure)
  set(PEPTFLOW_CLOSURE_${name} ${closure} CACHE INTERNAL "modules visible to ${name}")

  set(view ${PEPTFLOW_VIEWS_DIR}/${name})
  file(REMOVE_RECURSE ${view})
  file(MAKE_DIRECTORY ${view}/include/peptflow ${view}/src)
  foreach(m IN LISTS closure)
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/lib/include/peptflow/${m}
         ${view}/include/peptflow/${m} SYMBOLIC)
  endforeach()
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/lib/src/${name} ${view}/src/${name} SYMBOLIC)

  set(sources ${PEPTFLOW_ALL_SOURCES})
  list(FILTER sources INCLUDE REGEX "^src/${name}/")
  if(name STREQUAL "core")
    list(APPEND sources ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
  endif()
  add_library(peptflow_${name} OBJECT ${sources})
  target_include_directories(peptflow_${name} PRIVATE ${view}/include ${view}/src)
  # The modules it may use (usage requirements only: the objects come together in
  # peptflow::peptflow), then external libraries: Eigen, fmt and threads for every module,
  # HDF5 and Boost only where they are used (arg_LIBS).
  foreach(d IN LISTS arg_DEPS)
    target_link_libraries(peptflow_${name} PRIVATE peptflow_${d})
  endforeach()
  target_link_libraries(peptflow_${name} PRIVATE Eigen3::Eigen fmt::fmt Threads::Threads
                        ${arg_LIBS} peptflow_warnings)
  set_property(GLOBAL APPEND PROPERTY PEPTFLOW_MODULE_LIST ${name})
  set(PEPTFLOW_MODULES ${PEPTFLOW_MODULES} ${name} PARENT_SCOPE)
endfunction()
