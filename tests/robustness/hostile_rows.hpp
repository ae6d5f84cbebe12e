// tests/robustness/hostile_rows.hpp - the well-formed rows the hostile-input tests damage
// (hostile_input_test.cpp, hostile_read_test.cpp).
#pragma once

#include <string>

namespace peptflow::test {

inline constexpr const char* kBirminghamHeader = "Birmingham test\n\nSeparation=   600\n\n";
/// n Birmingham rows 0.1 ms apart from t0.
inline std::string birmingham_rows(int n, double t0 = 0.0) {
  std::string s;
  for (int i = 0; i < n; ++i) s += std::to_string(t0 + 0.1 * i) + "\t190.0\t168.7\t346.3\t142.8\n";
  return s;
}
inline constexpr const char* kCsvHeader = "t,x1,y1,z1,x2,y2,z2\n";
inline constexpr const char* kCsvRow = "0.5,1,2,0,4,5,600\n";

}  // namespace peptflow::test
