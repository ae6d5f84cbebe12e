list(APPEND PEPTFLOW_IO_SOURCES src/io/adac/adac.cpp src/io/adac/adac_encode.cpp
  src/io/adac/adac_parts.cpp)
