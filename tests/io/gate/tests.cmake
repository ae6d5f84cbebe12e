peptflow_add_test(test_io_gate io/gate/gate_test.cpp)
