list(APPEND PEPTFLOW_IO_SOURCES src/io/adac/adac.cpp)
