peptflow_add_test(test_io_ecat io/ecat/ecat_test.cpp)
