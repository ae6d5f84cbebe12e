// Siemens ECAT HR++ (ECAT 966) list mode: reader, encoder (see peptflow/io/ecat.hpp and
// docs/formats-ecat.md). Written from the public description only; no real file was seen.
#include "peptflow/io/ecat.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>

#include "io/word_blocks.hpp"
#include "peptflow/core/error.hpp"

namespace peptflow::io {

namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kTimeMark = 0x80000000u;
constexpr std::uint32_t kMsMask = (1u << 27) - 1;

std::uint32_t big_endian(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

std::uint64_t size_of(const fs::path& path) {
  std::error_code ec;
  const auto n = fs::file_size(path, ec);
  if (ec) throw IoError("read", path.string(), ec.message());
  return n;
}

/// A decoded coincidence of the 966 layout.
struct Event {
  std::uint32_t view, bin, det_a, det_b, ring_a, ring_b;
  bool random;
};

Event decode(std::uint32_t w) {
  Event e;
  e.view = w & 0x1FFu;
  e.bin = (w >> 9) & 0x1FFu;
  e.random = ((w >> 18) & 1u) != 0;
  e.det_a = (w >> 19) & 7u;
  e.det_b = (w >> 22) & 7u;
  e.ring_a = 8 * ((w >> 25) & 7u) + e.det_a;
  e.ring_b = 8 * ((w >> 28) & 7u) + e.det_b;
  return e;
}

class EcatReader final : public LorReader {
 public:
  EcatReader(std::vector<fs::path> parts, const EcatOptions& options)
      : parts_(std::move(parts)), o_(options) {
    info_ = probe_ecat(parts_, o_);
    file_ = std::make_unique<detail::WordBlocks>(parts_[0], 0);
  }

  const SourceInfo& info() const noexcept override { return info_; }
  ReadCounters counters() const override { return counters_; }

  bool next(LorBatch& out, std::size_t max_rows) override {
    out.clear();
    if (max_rows == 0) max_rows = 1;
    out.reserve(max_rows);
    while (out.size() < max_rows) {
      const unsigned char* p = file_->next_word();
      if (!p) {  // the end of this part: on to the next, time marks carry on
        if (part_ + 1 >= parts_.size()) break;
        file_ = std::make_unique<detail::WordBlocks>(parts_[++part_], 0);
        continue;
      }
      const std::uint32_t w = big_endian(p);
      if (w & kTimeMark) {
        time_mark(w & kMsMask, file_->offset());
      } else {
        event(w, out);
      }
    }
    return !out.empty();
  }

 private:
  void time_mark(std::uint32_t ms, std::uint64_t offset) {
    if (have_time_ && ms < ms_)
      throw InputError::at_byte(parts_[part_].string(), offset,
                                fmt::format("time mark {} ms after {} ms", ms, ms_));
    ms_ = ms;
    have_time_ = true;
    counters_["records: time marks"] += 1;
  }

  void event(std::uint32_t w, LorBatch& out) {
    const Event e = decode(w);
    const std::int64_t n = o_.detectors_per_ring;
    const std::int64_t tang = e.bin >= 256 ? std::int64_t{e.bin} - 512 : std::int64_t{e.bin};
    if (!have_time_) return skip("events: before the first time mark");
    if (e.random && !o_.keep_randoms) return skip("events: random (delayed)");
    if (e.ring_a >= o_.rings || e.ring_b >= o_.rings) return skip("events: ring out of range");
    if (2 * tang >= std::int64_t{o_.bins} || -2 * tang > std::int64_t{o_.bins})
      return skip("events: bin out of range");
    if (e.view >= o_.detectors_per_ring / 2) return skip("events: view out of range");
    // Detector pair (STIR's CListEventDataECAT966); >> on a negative tang floors.
    const auto det1 = static_cast<std::uint32_t>((e.view + (tang >> 1) + n) % n);
    const auto det2 = static_cast<std::uint32_t>((e.view - ((tang + 1) >> 1) + n / 2 + n) % n);
    const auto p1 = ecat_endpoint(det1, e.ring_a, o_);
    const auto p2 = ecat_endpoint(det2, e.ring_b, o_);
    out.push_back({static_cast<double>(ms_), p1[0], p1[1], p1[2], p2[0], p2[1], p2[2]});
    if (e.random) counters_["events: random (delayed), kept"] += 1;
  }

  void skip(const char* why) { counters_[why] += 1; }

  std::vector<fs::path> parts_;
  EcatOptions o_;
  SourceInfo info_;
  std::unique_ptr<detail::WordBlocks> file_;
  std::size_t part_ = 0;
  std::uint32_t ms_ = 0;
  bool have_time_ = false;
  ReadCounters counters_;
};

}  // namespace

void EcatOptions::validate() const {
  auto bad = [](const char* name, const std::string& why) { return OptionError(name, why); };
  if (!(ring_radius_mm > 0) || !std::isfinite(ring_radius_mm))
    throw bad("ecat.ring_radius_mm", "must be a positive length (mm)");
  if (!(depth_of_interaction_mm >= 0) || !std::isfinite(depth_of_interaction_mm))
    throw bad("ecat.depth_of_interaction_mm", "must be >= 0 mm");
  if (!(ring_spacing_mm > 0) || !std::isfinite(ring_spacing_mm))
    throw bad("ecat.ring_spacing_mm", "must be a positive length (mm)");
  if (rings == 0 || rings > 64) throw bad("ecat.rings", "must be in 1..64 (6 bits of ring)");
  if (detectors_per_ring < 2 || detectors_per_ring % 2 != 0 || detectors_per_ring > 1024)
    throw bad("ecat.detectors_per_ring", "must be even, in 2..1024 (views are 9 bits)");
  if (bins == 0 || bins > 512) throw bad("ecat.bins", "must be in 1..512 (9 bits)");
  if (!std::isfinite(rotation_deg)) throw bad("ecat.rotation_deg", "must be finite");
}

std::array<double, 3> ecat_endpoint(std::uint32_t detector, std::uint32_t ring,
                                    const EcatOptions& o) {
  const double r = o.ring_radius_mm + o.depth_of_interaction_mm;
  const double phi = 2.0 * std::numbers::pi * detector / o.detectors_per_ring +
                     o.rotation_deg * std::numbers::pi / 180.0;
  const double z = o.ring_spacing_mm * (static_cast<double>(ring) - (o.rings - 1) / 2.0);
  return {r * std::cos(phi), r * std::sin(phi), z};
}

std::vector<fs::path> ecat_parts(const fs::path& first) {
  const std::string stem = first.stem().string();
  const std::string ext = first.extension().string();
  const auto us = stem.rfind('_');
  if (us == std::string::npos || stem.substr(us + 1) != "1" || (ext != ".lm" && ext != ".LM"))
    return {first};
  std::vector<fs::path> parts{first};
  for (int k = 2;; ++k) {
    fs::path p = first.parent_path() / (stem.substr(0, us + 1) + std::to_string(k) + ext);
    std::error_code ec;
    if (!fs::exists(p, ec)) break;
    parts.push_back(std::move(p));
  }
  return parts;
}

SourceInfo probe_ecat(const std::vector<fs::path>& parts, const EcatOptions& options) {
  options.validate();
  if (parts.empty()) throw OptionError("input", "no input file given");
  SourceInfo info;
  info.format = Format::ecat;
  info.kind = DataKind::lors;
  info.paths = parts;
  info.columns.assign(LorBatch::column_names.begin(), LorBatch::column_names.end());
  std::uint64_t bytes = 0;
  for (const auto& p : parts) {
    const std::uint64_t n = size_of(p);
    if (n % 4 != 0)
      throw InputError::at_byte(p.string(), n - n % 4,
                                "a partial record at the end (records are 4 bytes)");
    bytes += n;
  }
  info.attributes["ecat_records"] = std::to_string(bytes / 4);
  info.attributes["ecat_ring_radius_mm"] = fmt::format("{}", options.ring_radius_mm);
  info.attributes["ecat_rotation_deg"] = fmt::format("{}", options.rotation_deg);
  return info;
}

std::unique_ptr<LorReader> open_ecat(const std::vector<fs::path>& parts,
                                     const EcatOptions& options) {
  return std::make_unique<EcatReader>(parts, options);
}

}  // namespace peptflow::io
