# cmake -P script: install, then build and run the consumer against the installed tree.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()
run(${CMAKE_COMMAND} --install ${PEPTFLOW_BUILD_DIR} --prefix ${prefix})
if(NOT EXISTS ${prefix}/bin/peptflow OR NOT EXISTS ${prefix}/include/peptflow/io/reader.hpp)
  message(FATAL_ERROR "install did not place the CLI and the headers under ${prefix}")
endif()
run(${CMAKE_COMMAND} -S ${CONSUMER_SOURCE} -B ${WORK_DIR}/build -G ${GENERATOR}
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/consumer ${SAMPLE})
if(NOT last_output STREQUAL "30026 712\n")
  message(FATAL_ERROR "consumer printed '${last_output}', expected '30026 712'")
endif()
message(STATUS "consumer built against the installed peptflow and read the sample")

# The C interface and the Python package are installed too.
if(NOT EXISTS ${prefix}/include/peptflow.h OR NOT EXISTS ${prefix}/lib/libpeptflow_c.so)
  message(FATAL_ERROR "install did not place peptflow.h and libpeptflow_c.so under ${prefix}")
endif()
if(PYTHON AND PYTHON_INSTALL_DIR)
  # The installed package imports and works without the build tree.
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/${PYTHON_INSTALL_DIR}
    ${PYTHON} -c "import peptflow, sys; t = peptflow.read_lors(sys.argv[1]); print(len(t), peptflow.__file__)"
    ${SAMPLE}
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "^30026 ${prefix}/")
    message(FATAL_ERROR "the installed Python package failed (${rc}): ${out}\n${err}")
  endif()
  message(STATUS "the installed Python package read the sample: ${out}")
endif()
