// adac.cpp - streaming reader of ADAC Forte list mode (layout: docs/formats-adac.md).
//
// Two streaming passes over the words of all parts, each through one fixed 1 MiB block:
// the first (at open) checks the headers and buffers and fits ticks per ms against the
// buffers' CPU times; the second (next()) decodes words into LoRs.
#include "peptflow/io/adac.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>

#include "io/adac/adac_layout.hpp"
#include "peptflow/core/error.hpp"

namespace peptflow::io {

namespace fs = std::filesystem;

namespace adac {

namespace {
constexpr std::uint32_t decode_bits(std::uint32_t word) noexcept {
  std::uint32_t v = 0;
  for (std::size_t k = 0; k < kValueBit.size(); ++k)
    if (((word >> kValueBit[k]) & 1u) == 0) v |= 1u << k;  // the stored bit is inverted
  return v;
}
}  // namespace

std::uint32_t decode_value(std::uint32_t word) noexcept { return decode_bits(word); }

}  // namespace adac

namespace {

using namespace adac;

constexpr std::size_t kBlockBytes = std::size_t{1} << 20;

/// The value bits all lie in word bits 8..21: a 16384-entry table of decode_value() over
/// those 14 bits (32 KiB, built at compile time) replaces the ten bit tests per word.
constexpr unsigned kLutShift = 8;
constexpr std::uint32_t kLutMask = 0x3FFFu;
static_assert([] {
  for (unsigned b : kValueBit)
    if (b < kLutShift || b > kLutShift + 13) return false;
  return true;
}());
using ValueLut = std::array<std::uint16_t, kLutMask + 1>;
constexpr ValueLut make_value_lut() {
  ValueLut lut{};
  for (std::uint32_t i = 0; i <= kLutMask; ++i)
    lut[i] = static_cast<std::uint16_t>(decode_bits(i << kLutShift));
  return lut;
}
// Not constexpr: 16384 entries exceed clang's default constexpr step limit (GCC may still
// fold it at compile time; clang fills it at start-up, once).
const ValueLut kValueLut = make_value_lut();

std::uint32_t le32(const unsigned char* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

struct FileCloser {
  void operator()(std::FILE* f) const noexcept { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

FilePtr open_file(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw IoError("read", path.string(), "it is a directory");
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) throw IoError("open", path.string(), std::strerror(errno));
  return f;
}

/// What the header of one part says, and its size.
struct PartHeader {
  std::uint64_t size = 0;
  std::int32_t separation_mm = 0;
  std::int32_t gantry_angle = 0;
  std::string text;
};

/// Reads and checks the fixed header of one part (InputError::at_byte for each problem).
PartHeader read_header(const fs::path& path) {
  FilePtr f = open_file(path);
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw IoError("read the size of", path.string(), ec.message());
  const std::string name = path.string();
  if (size < kHeaderBytes)
    throw InputError::at_byte(
        name, size,
        fmt::format("the file is {} bytes, shorter than the {}-byte header and first buffer start",
                    size, kHeaderBytes));
  if (size % 4 != 0)
    throw InputError::at_byte(
        name, size - size % 4,
        fmt::format("trailing partial word of {} bytes (the file size {} is not a multiple of 4)",
                    size % 4, size));
  std::array<unsigned char, kHeaderBytes> head{};
  if (std::fread(head.data(), 1, head.size(), f.get()) != head.size())
    throw IoError("read", name, std::ferror(f.get()) ? std::strerror(errno) : "unexpected end");
  PartHeader h;
  h.size = size;
  h.separation_mm = static_cast<std::int32_t>(le32(head.data()));
  h.gantry_angle = static_cast<std::int32_t>(le32(head.data() + 4));
  const char* text = reinterpret_cast<const char*>(head.data() + kTextOffset);
  h.text.assign(text, strnlen(text, kTextBytes));
  if (h.separation_mm <= 0 || h.separation_mm > kMaxSeparationMm)
    throw InputError::at_byte(name, 0,
                              fmt::format("head separation {} mm in the header is not in 1..{} mm",
                                          h.separation_mm, kMaxSeparationMm));
  const std::uint32_t marker = le32(head.data() + kFirstMarkerOffset);
  if (marker != kBufferMarker)
    throw InputError::at_byte(
        name, kFirstMarkerOffset,
        fmt::format("expected the buffer marker 0xFACEFACE after the header, found 0x{:08X}",
                    marker));
  return h;
}

/// Sequential little-endian words of one file from `start`, through one fixed block.
class WordFile {
 public:
  WordFile(const fs::path& path, std::uint64_t start)
      : path_(path), file_(open_file(path)), block_(kBlockBytes), next_offset_(start) {
    if (std::fseek(file_.get(), static_cast<long>(start), SEEK_SET) != 0)
      throw IoError("seek in", path_.string(), std::strerror(errno));
  }

  /// The next word, or false at the end of the file.
  bool next(std::uint32_t& word) {
    if (pos_ + 4 > len_) {
      if (!fill()) return false;
    }
    word = le32(block_.data() + pos_);
    pos_ += 4;
    offset_ = next_offset_;
    next_offset_ += 4;
    return true;
  }

  /// Byte offset of the word last returned by next().
  std::uint64_t offset() const noexcept { return offset_; }

 private:
  bool fill() {
    // Sizes were checked to be whole words, so a block never ends inside a word unless the
    // file changed under us.
    const std::size_t left = len_ - pos_;
    if (left != 0) throw InputError::in_file(path_.string(), "the file changed while being read");
    len_ = std::fread(block_.data(), 1, block_.size(), file_.get());
    pos_ = 0;
    if (len_ == 0) {
      if (std::ferror(file_.get())) throw IoError("read", path_.string(), std::strerror(errno));
      return false;
    }
    if (len_ % 4 != 0 && !std::feof(file_.get()))
      throw IoError("read", path_.string(), "short read");
    if (len_ % 4 != 0)
      throw InputError::in_file(path_.string(), "the file changed while being read");
    return true;
  }

  fs::path path_;
  FilePtr file_;
  std::vector<unsigned char> block_;
  std::size_t pos_ = 0;
  std::size_t len_ = 0;
  std::uint64_t offset_ = 0;
  std::uint64_t next_offset_ = 0;
};

/// The cumulative tick count of the acquisition clock from the 8-bit tags.
struct TickClock {
  bool started = false;
  std::uint32_t prev_tag = 0;
  std::int64_t ticks = 0;

  /// Advances by the increment to `tag`; returns true if it was a glitch (ignored).
  /// The first data word of the recording defines tick 0.
  bool advance(std::uint32_t tag) noexcept {
    if (!started) {
      started = true;
      prev_tag = tag;
      return false;
    }
    const std::uint32_t delta = (tag - prev_tag) & 0xFFu;  // mod 256
    prev_tag = tag;  // the next increment is from this tag, glitch or not
    if (delta >= kGlitchTicks) return true;
    ticks += delta;
    return false;
  }
};

/// Least-squares line through (CPU ms, ticks), by running means and co-moments (Welford),
/// which stays exact to rounding for hours of ms and 10^10 ticks.
struct LineFit {
  std::uint64_t n = 0;
  long double mean_x = 0, mean_y = 0, cxx = 0, cxy = 0;
  void add(long double x, long double y) noexcept {
    ++n;
    const long double dx = x - mean_x;
    mean_x += dx / static_cast<long double>(n);
    mean_y += (y - mean_y) / static_cast<long double>(n);
    cxx += dx * (x - mean_x);
    cxy += dx * (y - mean_y);
  }
};

std::string recording_name(const std::vector<fs::path>& parts) {
  if (parts.size() == 1) return parts.front().string();
  return fmt::format("{} (recording of {} parts)", parts.front().string(), parts.size());
}

/// The first pass: checks every buffer start, returns ticks per ms and the buffer count.
std::pair<double, std::uint64_t> calibrate(const std::vector<fs::path>& parts) {
  TickClock clock;
  LineFit fit;
  bool have_cpu = false;
  std::uint32_t first_cpu = 0, last_cpu = 0;
  fs::path last_cpu_file;
  for (const auto& part : parts) {
    WordFile words(part, kFirstMarkerOffset);
    std::uint32_t w = 0;
    while (words.next(w)) {
      if (w != kBufferMarker) {
        clock.advance(w >> kTagShift);
        continue;
      }
      const std::uint64_t marker_at = words.offset();
      std::uint32_t cpu = 0;
      if (!words.next(cpu))
        throw InputError::at_byte(
            part.string(), marker_at,
            "buffer marker 0xFACEFACE without a CPU time word (the file ends)");
      if (!have_cpu) {
        have_cpu = true;
        first_cpu = cpu;
      } else if (cpu < last_cpu) {
        throw InputError::at_byte(
            part.string(), words.offset(),
            fmt::format("CPU time {} ms of this buffer is before {} ms of the previous buffer{}",
                        cpu, last_cpu,
                        last_cpu_file == part ? "" : " (in " + last_cpu_file.string() + ")"));
      }
      last_cpu = cpu;
      last_cpu_file = part;
      fit.add(static_cast<long double>(cpu - first_cpu), static_cast<long double>(clock.ticks));
    }
  }
  const std::string name = recording_name(parts);
  if (fit.n < 2)
    throw InputError::in_file(
        name, fmt::format("cannot calibrate the clock: fewer than two buffers (found {})", fit.n));
  if (!(fit.cxx > 0))
    throw InputError::in_file(
        name, fmt::format("cannot calibrate the clock: all {} buffers have the same CPU time {} ms",
                          fit.n, first_cpu));
  const double slope = static_cast<double>(fit.cxy / fit.cxx);
  if (!std::isfinite(slope) || !(slope > 0))
    throw InputError::in_file(
        name,
        fmt::format("cannot calibrate the clock: the fitted {} ticks per ms over {} buffers is "
                    "not a positive number",
                    slope, fit.n));
  return {slope, fit.n};
}

/// The SourceInfo that the headers give (the reader adds the calibration attributes).
SourceInfo header_info(const std::vector<fs::path>& parts, const std::vector<PartHeader>& headers) {
  SourceInfo info;
  info.format = Format::adac;
  info.kind = DataKind::lors;
  info.paths = parts;
  info.separation_mm = static_cast<double>(headers.front().separation_mm);
  info.header_text = headers.front().text;
  for (auto c : LorBatch::column_names) info.columns.emplace_back(c);
  info.attributes["adac_gantry_angle"] = fmt::format("{}", headers.front().gantry_angle);
  return info;
}

/// One half-built event: which coordinates (10-bit values) and X words it has so far.
struct Event {
  std::uint32_t xa = 0, ya = 0, xb = 0, yb = 0;
  bool has_xa = false, has_ya = false, has_xb = false, has_yb = false;
  bool first = false, second = false;
  std::uint64_t words = 0;
  bool complete() const noexcept { return has_xa && has_ya && has_xb && has_yb && first && second; }
};

class AdacReader final : public LorReader {
 public:
  AdacReader(std::vector<fs::path> parts, std::vector<PartHeader> headers, double ticks_per_ms,
             std::uint64_t buffers)
      : parts_(std::move(parts)), headers_(std::move(headers)), ticks_per_ms_(ticks_per_ms) {
    separation_ = static_cast<double>(headers_.front().separation_mm);
    info_ = header_info(parts_, headers_);
    info_.attributes["adac_ticks_per_ms"] = fmt::format("{:.17g}", ticks_per_ms);
    info_.attributes["adac_buffers"] = fmt::format("{}", buffers);
  }

  const SourceInfo& info() const noexcept override { return info_; }

  bool next(LorBatch& out, std::size_t max_rows) override {
    out.clear();
    const std::size_t limit = std::max<std::size_t>(max_rows, 1);
    out.reserve(std::min<std::size_t>(limit, 1 << 16));
    while (out.size() < limit && !done_) {
      std::uint32_t w = 0;
      if (!file_ || !file_->next(w)) {
        open_next_part();
        continue;
      }
      if (w == kBufferMarker) {
        std::uint32_t cpu = 0;
        if (!file_->next(cpu))
          throw InputError::in_file(parts_[part_ - 1].string(),
                                    "the file changed while being read");
        ++buffers_;
        continue;
      }
      decode(w, out);
    }
    return !out.empty();
  }

  ReadCounters counters() const override {
    return {
        {"buffers", buffers_},
        {"words: data", data_words_},
        {"words: in LoRs", in_lors_},
        {"words: neither X nor Y", neither_},
        {"words: incomplete events dropped", dropped_},
        {"words: incomplete event at end", at_end_},
        {"words: glitch increments (time not advanced)", glitches_},
        {"words: both X and Y", both_},
        {"words: repeated coordinate in an event", repeated_},
    };
  }

 private:
  void open_next_part() {
    file_.reset();
    if (part_ >= parts_.size()) {
      at_end_ += event_.words;  // a half-built event when the recording ends
      event_ = Event{};
      done_ = true;
      return;
    }
    const fs::path& path = parts_[part_];
    std::error_code ec;
    if (fs::file_size(path, ec) != headers_[part_].size)
      throw InputError::in_file(path.string(), "the file changed since it was opened");
    file_ = std::make_unique<WordFile>(path, kFirstMarkerOffset);
    ++part_;
  }

  void decode(std::uint32_t w, LorBatch& out) {
    ++data_words_;
    if (clock_.advance(w >> kTagShift)) ++glitches_;
    const bool is_x = ((w >> kNotXBit) & 1u) == 0;
    const bool is_y = ((w >> kNotYBit) & 1u) == 0;
    if (!is_x && !is_y) {
      ++neither_;
      return;
    }
    if (is_x && is_y) ++both_;
    const std::uint32_t v = kValueLut[(w >> kLutShift) & kLutMask];  // == decode_value(w)
    const bool head_a = ((w >> kHeadABit) & 1u) != 0;
    if (is_x) {
      if (((w >> kPairBit) & 1u) != 0) {
        event_.second = true;
      } else {
        // A first X word starts a new event: whatever was half built is dropped.
        dropped_ += event_.words;
        event_ = Event{};
        event_.first = true;
      }
      set(head_a ? event_.xa : event_.xb, head_a ? event_.has_xa : event_.has_xb, v);
    }
    if (is_y) set(head_a ? event_.ya : event_.yb, head_a ? event_.has_ya : event_.has_yb, v);
    ++event_.words;
    if (!event_.complete()) return;
    const double t = static_cast<double>(clock_.ticks) / ticks_per_ms_;
    out.push_back({t, kMmPerUnit * event_.xa, kMmPerUnit * event_.ya, 0.0, kMmPerUnit * event_.xb,
                   kMmPerUnit * static_cast<double>(kHeadBYFlip - event_.yb), separation_});
    in_lors_ += event_.words;
    event_ = Event{};
  }

  void set(std::uint32_t& slot, bool& has, std::uint32_t v) noexcept {
    if (has) ++repeated_;
    slot = v;
    has = true;
  }

  std::vector<fs::path> parts_;
  std::vector<PartHeader> headers_;
  double ticks_per_ms_;
  double separation_ = 0;
  SourceInfo info_;

  std::size_t part_ = 0;  // index of the next part to open
  std::unique_ptr<WordFile> file_;
  bool done_ = false;
  TickClock clock_;
  Event event_;

  std::uint64_t buffers_ = 0, data_words_ = 0, in_lors_ = 0, neither_ = 0, dropped_ = 0,
                at_end_ = 0, glitches_ = 0, both_ = 0, repeated_ = 0;
};

}  // namespace

namespace {
std::vector<PartHeader> read_headers(const std::vector<fs::path>& parts) {
  if (parts.empty()) throw OptionError("input", "no ADAC file given");
  std::vector<PartHeader> headers;
  headers.reserve(parts.size());
  for (const auto& p : parts) {
    headers.push_back(read_header(p));
    if (headers.back().separation_mm != headers.front().separation_mm)
      throw InputError::at_byte(p.string(), 0,
                                fmt::format("head separation {} mm differs from {} mm in {}",
                                            headers.back().separation_mm,
                                            headers.front().separation_mm, parts.front().string()));
  }
  return headers;
}
}  // namespace

SourceInfo probe_adac(const std::vector<fs::path>& parts) {
  return header_info(parts, read_headers(parts));
}

std::unique_ptr<LorReader> open_adac(const std::vector<fs::path>& parts) {
  std::vector<PartHeader> headers = read_headers(parts);
  const auto [ticks_per_ms, buffers] = calibrate(parts);
  return std::make_unique<AdacReader>(parts, std::move(headers), ticks_per_ms, buffers);
}

}  // namespace peptflow::io
