# Proves that the build enforces the module order (docs/architecture.md): a source compiled
# with a module's include view (cmake/PeptflowModules.cmake) can include the headers of the
# modules below it but not those above it.
#   cmake -DCXX=... -DVIEWS=build/lib/views -DEIGEN=... -DWORK=dir -P check_upward_include.cmake
# Each case compiles one line `#include "peptflow/M/H.hpp"` with -fsyntax-only in the view
# of module V and expects success (downward or own) or failure (upward).
set(cases
  # view      header                               expected
  "grid       peptflow/core/batch.hpp              ok"
  "grid       peptflow/grid/eulerian.hpp           ok"
  "grid       peptflow/power/estimators.hpp        fail"
  "power      peptflow/grid/eulerian.hpp           ok"
  "power      peptflow/pipeline/experiment.hpp     fail"
  "config     peptflow/power/estimators.hpp        ok"
  "config     peptflow/pipeline/experiment.hpp     fail"
  "track      peptflow/reconstruct/birmingham.hpp  fail"
  "io         peptflow/sim/simulator.hpp           fail"
  "pipeline   peptflow/report/html.hpp             fail"
  "report     peptflow/pipeline/experiment.hpp     ok")
file(MAKE_DIRECTORY ${WORK})
set(failures 0)
foreach(c IN LISTS cases)
  string(REGEX REPLACE " +" ";" c "${c}")
  list(GET c 0 view)
  list(GET c 1 header)
  list(GET c 2 expected)
  set(src ${WORK}/${view}.cpp)
  file(WRITE ${src} "#include \"${header}\"\n")
  execute_process(
    COMMAND ${CXX} -std=c++20 -fsyntax-only -I${VIEWS}/${view}/include -I${VIEWS}/${view}/src
            -isystem ${EIGEN} ${src}
    RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(rc EQUAL 0)
    set(got ok)
  else()
    set(got fail)
  endif()
  if(expected STREQUAL "fail" AND got STREQUAL "fail" AND NOT err MATCHES "No such file")
    message(SEND_ERROR "${view} including ${header} failed, but not for a missing header:\n${err}")
    math(EXPR failures "${failures} + 1")
  elseif(NOT got STREQUAL expected)
    message(SEND_ERROR "${view} including ${header}: expected ${expected}, got ${got}\n${err}")
    math(EXPR failures "${failures} + 1")
  else()
    message(STATUS "${view} including ${header}: ${got} (as expected)")
  endif()
endforeach()
if(failures GREATER 0)
  message(FATAL_ERROR "${failures} case(s) of the module order are not enforced")
endif()
