# Every test that runs the real binary lives here (tests/cli), one executable per subject.
function(peptflow_add_cli_test name)
  peptflow_add_test(${name} ${ARGN})
  target_compile_definitions(${name} PRIVATE PEPTFLOW_CLI="$<TARGET_FILE:peptflow_cli>")
  add_dependencies(${name} peptflow_cli)
endfunction()

peptflow_add_cli_test(test_cli cli/cli_test.cpp cli/options_cli_test.cpp cli/tof_cli_test.cpp)
# Tracking from the command line (synthetic scenes of tests/track/scenes.hpp).
peptflow_add_cli_test(test_track_cli cli/track_cli_test.cpp)
# Runs `peptflow power` and renders its report in headless Chromium.
peptflow_add_cli_test(test_power_cli cli/power_cli_test.cpp cli/render_test.cpp)
# Runs killed or interrupted mid-way, and byte-identical outputs for any thread count / chunk
# (docs/robustness.md).
peptflow_add_cli_test(test_robustness_cli cli/kill_test.cpp cli/determinism_test.cpp)
# Hostile input round two through the CLI (docs/robustness.md).
peptflow_add_cli_test(test_cli_hostile cli/hostile_test.cpp)
