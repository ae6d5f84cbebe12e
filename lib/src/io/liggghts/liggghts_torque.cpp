// Torque log of LIGGGHTS `fix ave/time` (scalar mode).
#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "io/text_source.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/liggghts.hpp"

namespace peptflow::io {

void TorqueReadOptions::validate() const {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s))
    throw OptionError("dt_s", fmt::format("must be the simulation time step > 0 s, got {}", dt_s));
  if (column.empty()) throw OptionError("column", "must name a column of the log");
}

TorqueSeries read_torque_log(const std::filesystem::path& path, const TorqueReadOptions& options) {
  options.validate();
  detail::TextSource src(path);
  constexpr std::size_t kMax = 256;
  std::array<std::string_view, kMax + 1> f;
  std::vector<std::string> names;
  std::size_t want = 0;  // field index of the column
  TorqueSeries out;
  out.column = options.column;
  std::uint64_t names_line = 0;
  std::int64_t last_step = std::numeric_limits<std::int64_t>::min();
  std::string_view line;
  while (src.next_line(line)) {
    if (detail::is_blank(line)) continue;
    std::size_t p = line.find_first_not_of(" \t");
    if (line[p] == '#') {
      if (!out.time_s.empty())
        throw InputError::at_line(src.path(), src.line_number(),
                                  "comment line after the data rows");
      // The last comment line before the data names the columns.
      const std::size_t n = detail::split_fields(line.substr(p + 1), ' ', f.data(), f.size());
      names.assign(f.begin(), f.begin() + static_cast<std::ptrdiff_t>(std::min(n, kMax)));
      names_line = src.line_number();
      continue;
    }
    if (out.time_s.empty()) {
      if (names.empty())
        throw InputError::at_line(
            src.path(), src.line_number(),
            "no '# TimeStep ...' comment line names the columns before the data");
      want = names.size();
      for (std::size_t j = 1; j < names.size(); ++j)
        if (names[j] == options.column) want = j;
      if (want == names.size()) {
        std::string all;
        for (const auto& n : names) all += (all.empty() ? "" : " ") + n;
        throw InputError::at_line(src.path(), names_line,
                                  fmt::format("no column '{}' (columns: {})", options.column, all));
      }
    }
    const std::size_t n = detail::split_fields(line, ' ', f.data(), names.size() + 1);
    if (n != names.size())
      throw InputError::at_line(src.path(), src.line_number(),
                                fmt::format("expected {} fields, found {}", names.size(), n));
    std::int64_t step = 0;
    auto [q, ec] = std::from_chars(f[0].data(), f[0].data() + f[0].size(), step);
    if (ec != std::errc() || q != f[0].data() + f[0].size())
      throw InputError::at_line(src.path(), src.line_number(),
                                fmt::format("timestep '{}' is not an integer", f[0].substr(0, 40)));
    if (step < last_step)
      throw InputError::at_line(
          src.path(), src.line_number(),
          fmt::format("timestep {} after {}: timesteps run backwards", step, last_step));
    last_step = step;
    double v = 0.0;
    const bool ok = detail::parse_double(f[want], v);
    if (!ok || !std::isfinite(v))
      detail::bad_number(src.path(), src.line_number(), names[want], f[want], ok);
    out.time_s.push_back(static_cast<double>(step - options.step_origin) * options.dt_s);
    out.torque_Nm.push_back(v);
  }
  if (out.time_s.empty()) throw InputError::in_file(src.path(), "holds no data rows");
  return out;
}

}  // namespace peptflow::io
