peptflow_add_test(test_multi reconstruct/multi/multi_test.cpp reconstruct/multi/kernels_test.cpp
                  reconstruct/multi/weak_test.cpp)
