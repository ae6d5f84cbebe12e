# Benchmark of the HDF5 reader/writer (a program that prints a table; not a test).
#   peptflow_bench_hdf5 [--rows N] [--file PATH] [--chunk-rows R] [--extras] [--deflate L]
add_executable(peptflow_bench_hdf5 ${CMAKE_CURRENT_LIST_DIR}/bench_hdf5.cpp)
target_link_libraries(peptflow_bench_hdf5 PRIVATE peptflow::peptflow fmt::fmt peptflow_warnings)
