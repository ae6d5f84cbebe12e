list(APPEND PEPTFLOW_IO_SOURCES src/io/modular/modular.cpp src/io/modular/modular_geometry.cpp
  src/io/modular/modular_encode.cpp)
