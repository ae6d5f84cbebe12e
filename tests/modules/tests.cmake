# The module order of docs/architecture.md is enforced by the build: a header of a module
# above compiles nowhere below it (module_order), and every include of lib/ and apps/ is one
# lib/modules.cmake allows (module_graph).
get_target_property(peptflow_eigen_include Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
list(GET peptflow_eigen_include 0 peptflow_eigen_include)
add_test(NAME module_order
  COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DVIEWS=${PROJECT_BINARY_DIR}/lib/views
          -DEIGEN=${peptflow_eigen_include} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/tmp/module_order
          -P ${CMAKE_CURRENT_SOURCE_DIR}/modules/check_upward_include.cmake)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME module_graph
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/module-graph.py --check)
endif()
