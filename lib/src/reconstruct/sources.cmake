list(APPEND PEPTFLOW_RECONSTRUCT_SOURCES
  src/reconstruct/birmingham.cpp
  src/reconstruct/kernel.cpp
  src/reconstruct/stream.cpp
)
