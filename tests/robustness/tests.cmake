# Robustness (docs/robustness.md): hostile inputs of every reader, cancellation. The CLI's
# robustness (runs killed or interrupted mid-way, byte-identical outputs for any thread
# count / chunk) is tested in tests/cli.
peptflow_add_test(test_robustness robustness/hostile_input_test.cpp robustness/hostile_read_test.cpp
                  robustness/cancel_test.cpp)
