#include "peptflow/io/reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>

#include "peptflow/core/error.hpp"
#include "peptflow/core/huge_pages.hpp"
#include "peptflow/io/adac.hpp"
#include "peptflow/io/ecat.hpp"
#include "peptflow/io/gate.hpp"
#include "peptflow/io/hdf5.hpp"
#include "peptflow/io/liggghts.hpp"
#include "peptflow/io/modular.hpp"
#include "peptflow/io/text.hpp"

namespace peptflow::io {

namespace fs = std::filesystem;

namespace {

Format resolve(const fs::path& path, const ReadOptions& options) {
  return options.format == Format::automatic ? detect_format(path) : options.format;
}

/// Several files read one after the other as one stream. Times must keep increasing
/// across files (a recording split over files), else InputError at the first row.
template <class Batch>
class ConcatReader final : public BatchReader<Batch> {
 public:
  using Opener = std::unique_ptr<BatchReader<Batch>> (*)(const fs::path&, const ReadOptions&);
  ConcatReader(std::vector<fs::path> paths, const ReadOptions& options, Opener opener)
      : paths_(std::move(paths)), options_(options), opener_(opener) {
    current_ = opener_(paths_.front(), options_);
    info_ = current_->info();
    info_.paths = paths_;
    for (std::size_t k = 1; k < paths_.size(); ++k) {
      // Probe the others now, so that a bad file is reported before any row is used.
      SourceInfo other = probe(paths_[k], options_);
      if (other.kind != info_.kind)
        throw InputError::in_file(paths_[k].string(),
                                  fmt::format("holds {} but {} holds {}", to_string(other.kind),
                                              paths_.front().string(), to_string(info_.kind)));
      if (info_.declared_rows && other.declared_rows)
        *info_.declared_rows += *other.declared_rows;
      else
        info_.declared_rows.reset();
    }
  }
  const SourceInfo& info() const noexcept override { return info_; }
  bool next(Batch& out, std::size_t max_rows) override {
    while (true) {
      if (current_->next(out, max_rows)) {
        if (index_ > 0 && !checked_join_) {
          checked_join_ = true;
          if (out(0, 0) < last_time_)
            throw InputError::in_file(
                paths_[index_].string(),
                fmt::format("its first time {} ms is before the last time {} ms of {}", out(0, 0),
                            last_time_, paths_[index_ - 1].string()));
        }
        last_time_ = out(out.size() - 1, 0);
        return true;
      }
      for (const auto& [k, v] : current_->counters()) counters_[k] += v;
      if (++index_ >= paths_.size()) {
        current_.reset();
        return false;
      }
      current_ = opener_(paths_[index_], options_);
      checked_join_ = false;
    }
  }
  ReadCounters counters() const override {
    ReadCounters c = counters_;
    if (current_)
      for (const auto& [k, v] : current_->counters()) c[k] += v;
    return c;
  }

 private:
  std::vector<fs::path> paths_;
  ReadOptions options_;
  Opener opener_;
  std::unique_ptr<BatchReader<Batch>> current_;
  SourceInfo info_;
  std::size_t index_ = 0;
  bool checked_join_ = false;
  double last_time_ = 0;
  ReadCounters counters_;
};

std::unique_ptr<LorReader> open_one_lor_file(const fs::path& path, const ReadOptions& options) {
  switch (resolve(path, options)) {
    case Format::birmingham:
      return open_birmingham(path);
    case Format::csv:
      return open_csv_lors(path);
    case Format::hdf5:
      return open_hdf5_lors(path);
    case Format::adac:
      return open_adac({path});
    case Format::gate:
      return open_gate(path, options.gate_axes);
    case Format::ecat:
      return open_ecat({path}, options.ecat);
    case Format::modular:
      return open_modular(path, options.modular);
    case Format::liggghts:
      throw InputError::in_file(path.string(),
                                "is a LIGGGHTS dump: it holds particle positions, not LoRs");
    case Format::track:
      throw InputError::in_file(path.string(),
                                "is a track/ctrack location file: it holds locations, not LoRs");
    case Format::automatic:
      break;
  }
  throw InputError::in_file(path.string(), "unknown format");
}

std::unique_ptr<LocationReader> open_one_location_file(const fs::path& path,
                                                       const ReadOptions& options) {
  const Format f = resolve(path, options);
  switch (f) {
    case Format::csv:
      return open_csv_locations(path);
    case Format::hdf5:
      return open_hdf5_locations(path);
    case Format::track:
      return open_track_text(path);
    default:
      throw InputError::in_file(path.string(),
                                fmt::format("{} files hold LoRs, not locations", to_string(f)));
  }
}

void require_paths(const std::vector<fs::path>& paths) {
  if (paths.empty()) throw OptionError("input", "no input file given");
  // The same file twice would count its rows twice (or fail later on times running
  // backwards, far from the cause): say so up front.
  for (std::size_t i = 1; i < paths.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      std::error_code ec;
      if (paths[i].lexically_normal() == paths[j].lexically_normal() ||
          (fs::equivalent(paths[i], paths[j], ec) && !ec))
        throw InputError::in_file(paths[i].string(),
                                  fmt::format("is given twice (input {} is the same file as "
                                              "input {}): its rows would count twice",
                                              i + 1, j + 1));
    }
}

}  // namespace

SourceInfo probe(const fs::path& path, const ReadOptions& options) {
  switch (resolve(path, options)) {
    case Format::birmingham:
      return probe_birmingham(path);
    case Format::csv:
      return probe_csv(path);
    case Format::hdf5:
      return probe_hdf5(path);
    case Format::adac:
      return probe_adac(adac_parts(path));
    case Format::track:
      return probe_track_text(path);
    case Format::gate:
      return probe_gate(path, options.gate_axes);
    case Format::ecat:
      return probe_ecat(ecat_parts(path), options.ecat);
    case Format::modular:
      return probe_modular(path);
    case Format::liggghts: {
      // The header of the first step is enough; its time is not needed, so a dump without
      // ITEM: TIME can be probed without a time step.
      DumpReadOptions o = options.dump;
      if (!(o.dt_s > 0.0)) o.dt_s = 1.0;
      SourceInfo info = LiggghtsDumpReader({path}, o).info();
      info.attributes["dt_s"] = fmt::format("{}", options.dump.dt_s);
      return info;
    }
    case Format::automatic:
      break;
  }
  throw InputError::in_file(path.string(), "unknown format");
}

std::unique_ptr<LorReader> open_lors(const std::vector<fs::path>& paths,
                                     const ReadOptions& options) {
  require_paths(paths);
  // An ADAC recording is one reader over all its parts (time continues across them).
  if (resolve(paths.front(), options) == Format::adac) {
    std::vector<fs::path> parts = paths.size() == 1 ? adac_parts(paths.front()) : paths;
    for (const auto& p : parts)
      if (resolve(p, options) != Format::adac)
        throw InputError::in_file(p.string(), "is not an ADAC list-mode file like the others");
    return open_adac(parts);
  }
  // So is an ECAT HR++ recording (x_1.lm brings in x_2.lm, ...).
  if (resolve(paths.front(), options) == Format::ecat) {
    std::vector<fs::path> parts = paths.size() == 1 ? ecat_parts(paths.front()) : paths;
    for (const auto& p : parts)
      if (resolve(p, options) != Format::ecat)
        throw InputError::in_file(p.string(), "is not an ECAT list-mode file like the others");
    return open_ecat(parts, options.ecat);
  }
  if (paths.size() == 1) return open_one_lor_file(paths.front(), options);
  return std::make_unique<ConcatReader<LorBatch>>(paths, options, &open_one_lor_file);
}

std::unique_ptr<LocationReader> open_locations(const std::vector<fs::path>& paths,
                                               const ReadOptions& options) {
  require_paths(paths);
  // DEM dumps: one reader over all files (timesteps must keep increasing across them).
  if (resolve(paths.front(), options) == Format::liggghts) {
    for (const auto& p : paths)
      if (resolve(p, options) != Format::liggghts)
        throw InputError::in_file(p.string(),
                                  "is not a LIGGGHTS dump like " + paths.front().string());
    return std::make_unique<LiggghtsDumpReader>(paths, options.dump);
  }
  if (paths.size() == 1) return open_one_location_file(paths.front(), options);
  return std::make_unique<ConcatReader<LocationBatch>>(paths, options, &open_one_location_file);
}

namespace {
template <class Batch, class Reader>
Batch read_all(Reader& reader) {
  Batch all, chunk;
  // Room for the declared rows (a hint, capped: a corrupt header must not reserve
  // terabytes; untouched capacity costs address space only) instead of regrowing, which
  // copies the rows and touches fresh memory at each doubling.
  if (const auto n = reader.info().declared_rows)
    peptflow::detail::reserve_with_huge_pages(
        all.storage(), std::min<std::uint64_t>(*n, 1u << 24) * Batch::kCoreColumns);
  while (reader.next(chunk, 1 << 16)) all.append(chunk);
  return all;
}
}  // namespace

LorBatch read_all_lors(const std::vector<fs::path>& paths, const ReadOptions& options) {
  return read_all<LorBatch>(*open_lors(paths, options));
}

LocationBatch read_all_locations(const std::vector<fs::path>& paths, const ReadOptions& options) {
  return read_all<LocationBatch>(*open_locations(paths, options));
}

}  // namespace peptflow::io
