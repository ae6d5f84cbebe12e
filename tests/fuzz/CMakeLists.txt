# libFuzzer targets, one per reader (PEPTFLOW_FUZZ=ON, clang only; see docs/robustness.md).
# The top-level CMakeLists.txt compiles the whole library with
# -fsanitize=fuzzer-no-link,address,undefined when PEPTFLOW_FUZZ is on; each target here
# links the libFuzzer driver. Seed corpora: tests/fuzz/corpus/<target>/.
set(PEPTFLOW_FUZZ_TARGETS
  fuzz_birmingham
  fuzz_csv
  fuzz_hdf5
  fuzz_hdf5_schema
  fuzz_adac
  fuzz_liggghts_dump
  fuzz_liggghts_torque
  fuzz_measured
  fuzz_config
  fuzz_ecat
  fuzz_camera_text
  fuzz_modular
)
foreach(target IN LISTS PEPTFLOW_FUZZ_TARGETS)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE peptflow::peptflow peptflow_warnings)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_hdf5_schema PRIVATE hdf5::hdf5)  # writes the files it reads
add_custom_target(peptflow_fuzz DEPENDS ${PEPTFLOW_FUZZ_TARGETS})

# Writes the binary seeds (ADAC, HDF5) from data-samples/: make_seeds OUT_DIR.
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE peptflow::peptflow peptflow_warnings)
target_compile_definitions(fuzz_make_seeds PRIVATE
  PEPTFLOW_DATA_DIR="${PROJECT_SOURCE_DIR}/data-samples")
