list(APPEND PEPTFLOW_DEM_SOURCES
  src/dem/particles.cpp
  src/dem/virtual_pept.cpp
)
