# Robustness (docs/robustness.md): hostile inputs of every reader; with the CLI, runs
# killed or interrupted mid-way, and byte-identical outputs for any thread count / chunk.
peptflow_add_test(test_robustness robustness/hostile_input_test.cpp robustness/hostile_read_test.cpp
                  robustness/cancel_test.cpp)
if(PEPTFLOW_BUILD_APPS)
  peptflow_add_test(test_robustness_cli robustness/kill_test.cpp robustness/determinism_test.cpp)
  target_compile_definitions(test_robustness_cli PRIVATE PEPTFLOW_CLI="$<TARGET_FILE:peptflow_cli>")
  add_dependencies(test_robustness_cli peptflow_cli)
endif()
