peptflow_add_test(test_experiment pipeline/experiment_test.cpp pipeline/dem_test.cpp
                  pipeline/dem_vpept_sample_test.cpp
                  pipeline/shear_sample_test.cpp
                  pipeline/physical_tracer_test.cpp pipeline/dem_periodic_test.cpp)
