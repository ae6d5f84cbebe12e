list(APPEND PEPTFLOW_MILL_SOURCES
  src/config/experiment.cpp
  src/config/ini.cpp
)
