# The campaign workflow (scripts/workflow/): the campaign file's checks, runs and --skip-existing,
# the campaign report, the Snakemake workflow on the local cores (workflow:campaign, pytest), and
# the plain Slurm job-array path and the Snakemake Slurm profile through a real single-node Slurm
# started by the test (workflow:slurm; needs root, slurm-wlm and munge from install-deps.sh).
if(PEPTFLOW_BUILD_APPS)
  if(PEPTFLOW_PYTHON_EXECUTABLE)
    set(_wf_python ${PEPTFLOW_PYTHON_EXECUTABLE})
  else()
    find_program(_wf_python NAMES python3 HINTS /usr/bin NO_DEFAULT_PATH)
  endif()
  set(_wf_env "PEPTFLOW=$<TARGET_FILE:peptflow_cli>;PEPTFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  add_test(NAME workflow:campaign
    COMMAND ${_wf_python} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_campaign.py)
  set_tests_properties(workflow:campaign PROPERTIES TIMEOUT 600 ENVIRONMENT "${_wf_env}")
  add_test(NAME workflow:slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh
    ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/slurm)
  set_tests_properties(workflow:slurm PROPERTIES TIMEOUT 600 ENVIRONMENT "${_wf_env}")
endif()
