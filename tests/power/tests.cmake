peptflow_add_test(test_power power/estimators_test.cpp power/measured_test.cpp power/regime_test.cpp
                  power/uncertainty_test.cpp power/classical_test.cpp)
