# The CLI tests run the real binary.
peptflow_add_test(test_cli cli/cli_test.cpp)
target_compile_definitions(test_cli PRIVATE PEPTFLOW_CLI="$<TARGET_FILE:peptflow_cli>")
add_dependencies(test_cli peptflow_cli)
# Hostile input round two through the CLI (docs/robustness.md).
peptflow_add_test(test_cli_hostile cli/hostile_test.cpp)
target_compile_definitions(test_cli_hostile PRIVATE PEPTFLOW_CLI="$<TARGET_FILE:peptflow_cli>")
add_dependencies(test_cli_hostile peptflow_cli)
