# Benchmark of the reconstruction (prints a table): peptflow_bench_reconstruct [LORS]
add_executable(peptflow_bench_reconstruct ${CMAKE_CURRENT_LIST_DIR}/bench_reconstruct.cpp)
target_link_libraries(peptflow_bench_reconstruct PRIVATE peptflow::peptflow fmt::fmt
                      peptflow_warnings)
# The benchmark borrows the tests' small scene generator until the sim module lands.
target_include_directories(peptflow_bench_reconstruct PRIVATE ${PROJECT_SOURCE_DIR}/tests)
