list(APPEND PEPTFLOW_MILL_SOURCES
  src/grid/mill_frame.cpp
  src/grid/eulerian.cpp
  src/grid/options.cpp
  src/grid/bin.cpp
  src/grid/descriptors.cpp
  src/grid/partial.cpp
)
