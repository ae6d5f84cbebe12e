peptflow_add_test(test_io_modular io/modular/modular_test.cpp)
