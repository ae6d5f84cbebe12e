peptflow_add_test(test_sim sim/sim_test.cpp sim/ring_test.cpp)
