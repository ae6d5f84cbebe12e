// adac_parts: the files of one ADAC recording, x.da01, x.da02, ... and x.daNN_MM.
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <optional>
#include <system_error>

#include "peptflow/core/error.hpp"
#include "peptflow/io/adac.hpp"

namespace peptflow::io {

namespace fs = std::filesystem;

namespace {

/// (NN, MM) of an extension ".daNN" (MM = -1) or ".daNN_MM" (any case of "da").
std::optional<std::pair<int, int>> part_number(const std::string& ext) {
  auto digit = [&](std::size_t i) { return std::isdigit(static_cast<unsigned char>(ext[i])); };
  if ((ext.size() != 5 && ext.size() != 8) || ext[0] != '.' ||
      std::tolower(static_cast<unsigned char>(ext[1])) != 'd' ||
      std::tolower(static_cast<unsigned char>(ext[2])) != 'a' || !digit(3) || !digit(4))
    return std::nullopt;
  const int nn = 10 * (ext[3] - '0') + (ext[4] - '0');
  if (ext.size() == 5) return std::pair{nn, -1};
  if (ext[5] != '_' || !digit(6) || !digit(7)) return std::nullopt;
  return std::pair{nn, 10 * (ext[6] - '0') + (ext[7] - '0')};
}

std::string part_name(int nn, int mm) {
  return mm < 0 ? fmt::format(".da{:02d}", nn) : fmt::format(".da{:02d}_{:02d}", nn, mm);
}

}  // namespace

std::vector<fs::path> adac_parts(const fs::path& first) {
  const auto number = part_number(first.extension().string());
  // Only the first part brings in the others: x.da01, x.da01_00 or x.da01_01.
  if (!number || number->first != 1 || number->second > 1) return {first};
  std::error_code ec;
  if (!fs::is_regular_file(first, ec)) return {first};
  const fs::path dir = first.parent_path().empty() ? fs::path(".") : first.parent_path();
  const std::string stem = first.stem().string();
  struct Part {
    int nn, mm;
    fs::path path;
  };
  std::vector<Part> found;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec) || it->path().stem().string() != stem) continue;
    if (const auto n = part_number(it->path().extension().string()))
      found.push_back({n->first, n->second, first.parent_path() / it->path().filename()});
  }
  if (ec) throw IoError("list", dir.string(), ec.message());
  std::sort(found.begin(), found.end(), [](const Part& a, const Part& b) {
    return std::pair{a.nn, a.mm} < std::pair{b.nn, b.mm};
  });
  // x.da01 and x.DA01 side by side: one recording cannot be told from the other.
  for (std::size_t k = 1; k < found.size(); ++k)
    if (found[k].nn == found[k - 1].nn && found[k].mm == found[k - 1].mm)
      throw InputError::in_file(found[k].path.string(),
                                fmt::format("and {} are the same part of one recording (names "
                                            "differ only in case): list the parts explicitly",
                                            found[k - 1].path.string()));
  // Parts before `first` (x.da01_00 when x.da01_01 was named) are not ours to add.
  while (!found.empty() &&
         std::pair{found.front().nn, found.front().mm} < std::pair{number->first, number->second})
    found.erase(found.begin());
  // Consecutive: NN runs 1, 2, ...; within an NN, the plain .daNN first, then MM from its
  // first value (00 or 01) up by one.
  std::vector<fs::path> parts;
  int nn = 0, mm = -2;
  for (const Part& p : found) {
    const bool next_nn = p.nn == nn + 1 && (p.mm <= 1);
    const bool next_mm = p.nn == nn && (mm == -1 ? p.mm <= 1 : p.mm == mm + 1);
    if (!next_nn && !next_mm) {
      const std::string missing =
          p.nn == nn ? stem + part_name(nn, mm < 0 ? 1 : mm + 1) : stem + part_name(nn + 1, -1);
      throw InputError::in_file(
          p.path.string(),
          fmt::format("is a part of the recording {} but {} (or its parts) before it is missing: "
                      "the recording has a gap (list the parts to read explicitly to read it "
                      "anyway)",
                      first.string(), missing));
    }
    nn = p.nn, mm = p.mm;
    parts.push_back(p.path);
  }
  return parts;
}

}  // namespace peptflow::io
