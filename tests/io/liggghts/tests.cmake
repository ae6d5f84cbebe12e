# Unit tests of the dump/torque readers, and an end-to-end run of the tiny LIGGGHTS mill
# (scripts/dem/run_case.sh --preset tiny; fails clearly if liggghts is not installed:
# scripts/install-liggghts.sh).
peptflow_add_test(test_io_liggghts io/liggghts/liggghts_test.cpp io/liggghts/liggghts_mill_test.cpp)
