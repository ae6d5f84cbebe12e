list(APPEND PEPTFLOW_PIPELINE_SOURCES
  src/pipeline/classes.cpp
  src/pipeline/experiment.cpp
)
