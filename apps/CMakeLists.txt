add_subdirectory(peptflow)
add_subdirectory(bench)
