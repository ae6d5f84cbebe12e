peptflow_add_test(test_grid grid/mill_frame_test.cpp grid/eulerian_test.cpp grid/descriptors_test.cpp
  grid/partial_test.cpp)
