list(APPEND PEPTFLOW_IO_SOURCES src/io/hdf5/hdf5.cpp)
