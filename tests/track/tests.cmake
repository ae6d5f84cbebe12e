# Tracking: filters, linking, velocities, circle fit (synthetic scenes made in the tests).
peptflow_add_test(test_track
  track/real_recordings_test.cpp
  track/track_test.cpp track/link_test.cpp track/velocity_test.cpp
  track/one_tracer_test.cpp track/periodic_test.cpp track/ldlt4_test.cpp)
