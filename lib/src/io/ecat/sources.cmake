list(APPEND PEPTFLOW_IO_SOURCES src/io/ecat/ecat.cpp src/io/ecat/ecat_encode.cpp)
