peptflow_add_test(test_io_adac io/adac/adac_test.cpp)
