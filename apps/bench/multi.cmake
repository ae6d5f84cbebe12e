# Multi-tracer reconstruction benchmark: speed, accuracy vs truth, tracers found.
add_executable(peptflow_bench_multi ${CMAKE_CURRENT_LIST_DIR}/bench_multi.cpp)
target_link_libraries(peptflow_bench_multi PRIVATE peptflow::peptflow fmt::fmt peptflow_warnings)
