list(APPEND PEPTFLOW_IO_SOURCES src/io/gate/gate.cpp)
