list(APPEND PEPTFLOW_MULTI_SOURCES
  src/reconstruct/multi/cutpoints.cpp
  src/reconstruct/multi/sample.cpp
  src/reconstruct/multi/pairs.cpp
  src/reconstruct/multi/clusters.cpp
  src/reconstruct/multi/refine.cpp
  src/reconstruct/multi/multi.cpp
)
