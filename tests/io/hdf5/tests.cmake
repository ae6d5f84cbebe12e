peptflow_add_test(test_io_hdf5 io/hdf5/hdf5_test.cpp)
