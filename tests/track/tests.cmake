# Tracking: filters, linking, velocities, circle fit (synthetic scenes made in the tests).
peptflow_add_test(test_track
  track/real_recordings_test.cpp
  track/track_test.cpp track/link_test.cpp track/velocity_test.cpp
  track/one_tracer_test.cpp track/periodic_test.cpp)
if(PEPTFLOW_BUILD_APPS)
  peptflow_add_test(test_track_cli track/track_cli_test.cpp)
  target_compile_definitions(test_track_cli PRIVATE PEPTFLOW_CLI="$<TARGET_FILE:peptflow_cli>")
  add_dependencies(test_track_cli peptflow_cli)
endif()
