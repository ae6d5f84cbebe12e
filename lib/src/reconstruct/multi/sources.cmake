list(APPEND PEPTFLOW_MULTI_SOURCES
  src/reconstruct/multi/cutpoints.cpp
  src/reconstruct/multi/sample.cpp
  src/reconstruct/multi/pairs.cpp
  src/reconstruct/multi/clusters.cpp
  src/reconstruct/multi/refine.cpp
  src/reconstruct/multi/multi.cpp
)
# The pair kernel's baseline and AVX-512 clones must compute identical floats: no FMA
# contraction (GCC contracts by default where the target has FMA).
set_source_files_properties(src/reconstruct/multi/pairs.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
