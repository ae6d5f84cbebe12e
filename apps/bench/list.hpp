// apps/bench/list.hpp - the comma-separated lists the benchmark programs take as options.
#pragma once

#include <string>
#include <vector>

namespace peptflow::bench {

/// The items of a comma-separated list ("a,b,,c" -> a, b, c).
inline std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  for (std::size_t start = 0; start <= s.size();) {
    std::size_t end = s.find(',', start);
    if (end == std::string::npos) end = s.size();
    if (end > start) out.push_back(s.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

}  // namespace peptflow::bench
