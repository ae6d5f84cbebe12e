list(APPEND PEPTFLOW_IO_SOURCES src/io/track_text/track_text.cpp)
