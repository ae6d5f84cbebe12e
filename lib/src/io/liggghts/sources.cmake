list(APPEND PEPTFLOW_IO_SOURCES src/io/liggghts/liggghts_dump.cpp src/io/liggghts/liggghts_torque.cpp)
