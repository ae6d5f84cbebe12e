add_subdirectory(peptflow)
