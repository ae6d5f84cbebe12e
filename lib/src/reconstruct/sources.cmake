list(APPEND PEPTFLOW_RECONSTRUCT_SOURCES
  src/reconstruct/birmingham.cpp
  src/reconstruct/kernel.cpp
  src/reconstruct/kernel_select.cpp
  src/reconstruct/options.cpp
  src/reconstruct/reconstruct.cpp
  src/reconstruct/stream.cpp
  src/reconstruct/tof.cpp
)
# sqrt never sets errno for the kernel's (positive) arguments; without errno the compiler
# can use vector square roots. Results are unchanged (sqrt is correctly rounded either way).
# -Wno-psabi: GCC notes that passing 64-byte vectors changed ABI in GCC 4.6; these helpers
# are internal (always inlined), so no ABI is involved.
set_source_files_properties(src/reconstruct/kernel.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-Wno-psabi")
