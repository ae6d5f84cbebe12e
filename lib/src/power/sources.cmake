list(APPEND PEPTFLOW_MILL_SOURCES
  src/power/estimators.cpp
  src/power/charge_state.cpp
  src/power/measured.cpp
  src/power/shell_power.cpp
  src/power/regime.cpp
  src/power/uncertainty.cpp
  src/power/classical.cpp
)
