# Benchmark programs: they print tables (throughput, memory, error); they are not tests.
add_executable(peptflow_bench_io bench_io.cpp)
target_link_libraries(peptflow_bench_io PRIVATE peptflow::peptflow fmt::fmt peptflow_warnings)
include(hdf5.cmake)
include(multi.cmake)
# The C++ side of the Python-overhead benchmark (scripts/bench-python.sh).
add_executable(peptflow_bench_python_overhead bench_python_overhead.cpp)
target_link_libraries(peptflow_bench_python_overhead PRIVATE peptflow::peptflow fmt::fmt
                      peptflow_warnings)
add_executable(peptflow_bench_load bench_load.cpp)
target_link_libraries(peptflow_bench_load PRIVATE peptflow::peptflow fmt::fmt peptflow_warnings)
# Whole-process `peptflow reconstruct` runs from HDF5 and CSV, against a baseline binary.
add_executable(peptflow_bench_process bench_process.cpp)
target_link_libraries(peptflow_bench_process PRIVATE peptflow::peptflow fmt::fmt peptflow_warnings)
# Read throughput and peak RSS of the ECAT HR++, GATE and track/ctrack readers.
add_executable(peptflow_bench_readers bench_readers.cpp)
target_link_libraries(peptflow_bench_readers PRIVATE peptflow::peptflow fmt::fmt peptflow_warnings)
# In-memory kernel speed and error (birmingham, robust, multi) against a baseline build of the
# same program linked with an older libpeptflow.a (-DPEPTFLOW_BENCH_BASELINE_LIB=...).
add_executable(peptflow_bench_kernel bench_kernel.cpp)
target_link_libraries(peptflow_bench_kernel PRIVATE peptflow::peptflow fmt::fmt peptflow_warnings)
set(PEPTFLOW_BENCH_BASELINE_LIB "" CACHE FILEPATH "older libpeptflow.a for peptflow_bench_kernel_baseline")
if(PEPTFLOW_BENCH_BASELINE_LIB)
  add_executable(peptflow_bench_kernel_baseline bench_kernel.cpp)
  target_include_directories(peptflow_bench_kernel_baseline PRIVATE ${PROJECT_SOURCE_DIR}/lib/include)
  target_link_libraries(peptflow_bench_kernel_baseline PRIVATE ${PEPTFLOW_BENCH_BASELINE_LIB}
                        Eigen3::Eigen fmt::fmt hdf5::hdf5 Boost::program_options Threads::Threads)
endif()
# Tracking speed (filter, link, velocities) in memory and as `peptflow track` processes; the
# baseline build links an older libpeptflow.a (PEPTFLOW_BENCH_BASELINE_LIB) to compare outputs.
add_executable(peptflow_bench_track bench_track.cpp)
target_link_libraries(peptflow_bench_track PRIVATE peptflow::peptflow fmt::fmt peptflow_warnings)
if(PEPTFLOW_BENCH_BASELINE_LIB)
  add_executable(peptflow_bench_track_baseline bench_track.cpp)
  target_include_directories(peptflow_bench_track_baseline PRIVATE ${PROJECT_SOURCE_DIR}/lib/include)
  target_link_libraries(peptflow_bench_track_baseline PRIVATE ${PEPTFLOW_BENCH_BASELINE_LIB}
                        Eigen3::Eigen fmt::fmt hdf5::hdf5 Boost::program_options Threads::Threads)
endif()
# Simulator speed on 1 and 2 threads (wall and CPU, one run), faces and ring cameras.
add_executable(peptflow_bench_sim bench_sim.cpp)
target_link_libraries(peptflow_bench_sim PRIVATE peptflow::peptflow fmt::fmt peptflow_warnings)
# What two simulator workers cost each other when they run at once (the slice generator of
# lib/src/sim, an internal header), per slice, load-independent.
add_executable(peptflow_bench_sim_overlap bench_sim_overlap.cpp)
target_include_directories(peptflow_bench_sim_overlap PRIVATE ${PROJECT_SOURCE_DIR}/lib/src/sim)
target_link_libraries(peptflow_bench_sim_overlap PRIVATE peptflow::peptflow fmt::fmt
                      peptflow_warnings)
# Time of flight: reconstruction error against the coincidence timing resolution.
add_executable(peptflow_bench_tof bench_tof.cpp)
target_link_libraries(peptflow_bench_tof PRIVATE peptflow::peptflow fmt::fmt peptflow_warnings)
