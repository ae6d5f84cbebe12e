peptflow_add_test(test_reconstruct
  reconstruct/birmingham_test.cpp
  reconstruct/stream_test.cpp
  reconstruct/options_test.cpp
  reconstruct/tof_test.cpp
)
