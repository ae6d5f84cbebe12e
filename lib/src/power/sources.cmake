list(APPEND PEPTFLOW_MILL_SOURCES
  src/power/estimators.cpp
  src/power/measured.cpp
  src/power/regime.cpp
  src/power/uncertainty.cpp
  src/power/classical.cpp
  src/power/experiment.cpp
)
