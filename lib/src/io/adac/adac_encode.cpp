// adac_encode.cpp - writes LoRs in the ADAC Forte list-mode layout (docs/formats-adac.md).
//
// Written from the layout description, not from the reader: the reader is tested against
// this encoder, so the two share only the layout's constants and bit table (adac_layout.hpp).
#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "io/adac/adac_layout.hpp"
#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/adac.hpp"

namespace peptflow::io {

namespace fs = std::filesystem;

namespace adac {

std::uint32_t encode_value(std::uint32_t v) noexcept {
  std::uint32_t bits = 0;
  for (std::size_t k = 0; k < kValueBit.size(); ++k)
    if (((v >> k) & 1u) == 0) bits |= 1u << kValueBit[k];  // stored inverted
  return bits;
}

}  // namespace adac

namespace {

using namespace adac;

constexpr double kDefaultTicksPerMs = 1000.0;
constexpr std::uint32_t kDefaultWordsPerBuffer = 4096;
/// Largest tick step the encoder writes between two words (below the glitch threshold).
constexpr std::int64_t kMaxStep = 128;

/// splitmix64: a small deterministic generator for the noise bits.
struct SplitMix {
  std::uint64_t state;
  std::uint32_t next() noexcept {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<std::uint32_t>((z ^ (z >> 31)) >> 16);
  }
};

/// The 10-bit unit of a coordinate (mm), or an Error naming the row and column.
std::uint32_t quantise(double mm, std::size_t row, std::string_view column, bool flipped) {
  const double units = mm / kMmPerUnit;
  // Head B's y is stored as v with y = 0.59 (1024 - v).
  const double stored =
      flipped ? static_cast<double>(kHeadBYFlip) - std::nearbyint(units) : std::nearbyint(units);
  if (!std::isfinite(mm) || stored < 0 || stored > 1023)
    throw Error(
        fmt::format("encode_adac: row {}: {} = {} mm is outside the layout's range ({:.2f} .. "
                    "{:.2f} mm in {} mm units)",
                    row, column, mm, flipped ? kMmPerUnit : 0.0,
                    kMmPerUnit * (flipped ? 1024 : 1023), kMmPerUnit));
  return static_cast<std::uint32_t>(stored);
}

class Encoder {
 public:
  Encoder(const AdacEncodeOptions& o)
      : ticks_per_ms_(o.ticks_per_ms == 0 ? kDefaultTicksPerMs : o.ticks_per_ms),
        words_per_buffer_(o.words_per_buffer == 0 ? kDefaultWordsPerBuffer : o.words_per_buffer),
        start_cpu_(o.start_cpu_ms),
        first_tag_(o.first_tag),
        noisy_(o.noise_seed != 0),
        noise_{o.noise_seed} {
    write_buffer();  // the first buffer starts at byte 1008, before any data word
  }

  /// Writes a word with flag and value bits `bits` at cumulative tick `tick` (>= the last).
  void word(std::uint32_t bits, std::int64_t tick, bool y_word) {
    for (;;) {
      if (!started_ && tick > 0) {  // the first data word of a recording is tick 0
        raw(filler(), 0, false);
        continue;
      }
      const bool due = words_since_buffer_ >= words_per_buffer_;
      std::int64_t target = 0;
      if (due) {
        target = buffer_tick();
        if (target == tick_) {
          write_buffer();
          continue;
        }
      }
      // A due buffer needs the tick count on a whole CPU ms: a filler word lands there.
      const bool buffer_first = due && target <= tick;
      const std::int64_t goal = buffer_first ? target : tick;
      if (goal - tick_ > kMaxStep) {
        raw(filler(), tick_ + kMaxStep, false);
        continue;
      }
      if (buffer_first) {
        raw(filler(), goal, false);
        continue;
      }
      raw(bits, tick, y_word);
      return;
    }
  }

  /// Ends the recording with at least two buffers (the reader's calibration needs two).
  void finish() {
    while (buffers_ < 2) {
      const std::int64_t target = buffer_tick();
      if (!started_)
        raw(filler(), 0, false);
      else if (target == tick_)
        write_buffer();
      else
        raw(filler(), std::min(target, tick_ + kMaxStep), false);
    }
  }

  std::int64_t ticks_of(double t_ms) const noexcept {
    return static_cast<std::int64_t>(std::llround(t_ms * ticks_per_ms_));
  }
  double ticks_per_ms() const noexcept { return ticks_per_ms_; }

  std::vector<std::uint32_t> body;         // the words from byte 1008 on
  std::vector<std::size_t> buffer_starts;  // index in body of each buffer marker
  std::uint64_t buffers_ = 0, data_words_ = 0, filler_words_ = 0;

 private:
  std::uint32_t filler() const noexcept { return (1u << kNotXBit) | (1u << kNotYBit); }

  /// Tick of the next buffer: the first whole CPU ms (after the last buffer's) whose tick
  /// count is not behind the current one.
  std::int64_t buffer_tick() {
    while (target_of(next_ms_) < tick_) ++next_ms_;
    return target_of(next_ms_);
  }
  std::int64_t target_of(std::uint64_t ms) const noexcept {
    return static_cast<std::int64_t>(std::llround(static_cast<double>(ms) * ticks_per_ms_));
  }

  void write_buffer() {
    const std::uint64_t cpu = start_cpu_ + next_ms_;
    if (cpu > std::numeric_limits<std::uint32_t>::max())
      throw Error("encode_adac: the CPU time passes 2^32 ms (start_cpu_ms too large)");
    buffer_starts.push_back(body.size());
    body.push_back(kBufferMarker);
    body.push_back(static_cast<std::uint32_t>(cpu));
    ++buffers_;
    ++next_ms_;
    words_since_buffer_ = 0;
  }

  void raw(std::uint32_t bits, std::int64_t tick, bool y_word) {
    if (bits == filler()) ++filler_words_;
    std::uint32_t noise = 0;
    if (noisy_) noise = noise_.next() & (kIgnoredBits | (y_word ? (1u << kPairBit) : 0u));
    const std::uint32_t tag = static_cast<std::uint32_t>(
        (static_cast<std::uint64_t>(first_tag_) + static_cast<std::uint64_t>(tick)) & 0xFFu);
    std::uint32_t w = (tag << kTagShift) | bits | noise;
    if (w == kBufferMarker)
      w ^= 1u;  // bit 0 is unused: never write a data word that reads as a marker
    body.push_back(w);
    tick_ = tick;
    started_ = true;
    ++words_since_buffer_;
    ++data_words_;
  }

  double ticks_per_ms_;
  std::uint32_t words_per_buffer_;
  std::uint64_t start_cpu_;
  std::uint32_t first_tag_;
  bool noisy_;
  SplitMix noise_;
  std::int64_t tick_ = 0;  // cumulative tick of the last data word
  bool started_ = false;
  std::uint64_t next_ms_ = 0;  // CPU ms (after start) of the next buffer
  std::uint32_t words_since_buffer_ = 0;
};

void put32(std::vector<std::uint8_t>& out, std::uint32_t w) {
  for (int b = 0; b < 4; ++b) out.push_back(static_cast<std::uint8_t>(w >> (8 * b)));
}

std::vector<std::uint8_t> header_bytes(const AdacEncodeOptions& o) {
  std::vector<std::uint8_t> h;
  h.reserve(kFirstMarkerOffset);
  put32(h, static_cast<std::uint32_t>(static_cast<std::int32_t>(o.separation_mm)));
  put32(h, static_cast<std::uint32_t>(o.gantry_angle));
  h.insert(h.end(), o.header_text.begin(), o.header_text.end());
  h.resize(kFirstMarkerOffset, 0);
  return h;
}

std::string part_extension(const std::string& first_ext, std::size_t n) {
  return fmt::format("{}{:02d}", first_ext.substr(0, 3), n);
}

}  // namespace

void AdacEncodeOptions::validate() const {
  if (!std::isfinite(separation_mm) || separation_mm <= 0 || separation_mm > kMaxSeparationMm ||
      separation_mm != std::floor(separation_mm))
    throw OptionError("separation_mm", fmt::format("{} is not a whole number of mm in 1..{}",
                                                   separation_mm, kMaxSeparationMm));
  if (header_text.size() > kTextBytes)
    throw OptionError("header_text", fmt::format("{} bytes, at most {} fit in the header",
                                                 header_text.size(), kTextBytes));
  if (header_text.find('\0') != std::string::npos)
    throw OptionError("header_text", "contains a NUL byte (the text ends at the first NUL)");
  if (ticks_per_ms != 0 &&
      !(std::isfinite(ticks_per_ms) && ticks_per_ms >= 1 && ticks_per_ms <= 1e6))
    throw OptionError("ticks_per_ms",
                      fmt::format("{} is not 0 (automatic) or in 1..1e6", ticks_per_ms));
  if (first_tag > 255)
    throw OptionError("first_tag", fmt::format("{} is not in 0..255", first_tag));
}

AdacEncoding encode_adac_parts(const LorBatch& lors, const AdacEncodeOptions& options,
                               std::size_t parts) {
  options.validate();
  if (parts == 0) throw OptionError("parts", "must be at least 1");
  Encoder enc(options);
  const double max_t = 9.0e15 / enc.ticks_per_ms();  // ticks stay exact in a double
  constexpr double kZTolerance = 1e-6;               // mm
  double last_t = 0;
  for (std::size_t i = 0; i < lors.size(); ++i) {
    const double t = lors(i, LorBatch::t);
    if (!std::isfinite(t) || t < 0 || t > max_t)
      throw Error(fmt::format("encode_adac: row {}: t = {} ms is not in 0..{} ms", i, t, max_t));
    if (t < last_t)
      throw Error(fmt::format("encode_adac: row {}: t = {} ms is before the previous row's {} ms",
                              i, t, last_t));
    last_t = t;
    if (!(std::abs(lors(i, LorBatch::z1)) <= kZTolerance) ||
        !(std::abs(lors(i, LorBatch::z2) - options.separation_mm) <= kZTolerance))
      throw Error(fmt::format(
          "encode_adac: row {}: z1 = {} mm, z2 = {} mm; the ADAC frame has z1 = 0, z2 = {} mm", i,
          lors(i, LorBatch::z1), lors(i, LorBatch::z2), options.separation_mm));
    const std::uint32_t xa = quantise(lors(i, LorBatch::x1), i, "x1", false);
    const std::uint32_t ya = quantise(lors(i, LorBatch::y1), i, "y1", false);
    const std::uint32_t xb = quantise(lors(i, LorBatch::x2), i, "x2", false);
    const std::uint32_t yb = quantise(lors(i, LorBatch::y2), i, "y2", true);

    const std::uint32_t head_a = 1u << kHeadABit;
    const std::uint32_t x_word = 1u << kNotYBit;  // bit 7 = 0: X; bit 9 = 1: not Y
    const std::uint32_t y_word = 1u << kNotXBit;  // bit 9 = 0: Y; bit 7 = 1: not X
    const std::uint32_t pair = 1u << kPairBit;
    const std::uint32_t xa_bits = x_word | head_a | encode_value(xa);
    const std::uint32_t ya_bits = y_word | head_a | encode_value(ya);
    const std::uint32_t xb_bits = x_word | encode_value(xb);
    const std::uint32_t yb_bits = y_word | encode_value(yb);
    const std::int64_t tick = enc.ticks_of(t);
    if (i % 2 == 0) {  // head A's X word first
      enc.word(xa_bits, tick, false);
      enc.word(ya_bits, tick, true);
      enc.word(xb_bits | pair, tick, false);
      enc.word(yb_bits, tick, true);
    } else {  // head B's X word first
      enc.word(xb_bits, tick, false);
      enc.word(yb_bits, tick, true);
      enc.word(xa_bits | pair, tick, false);
      enc.word(ya_bits, tick, true);
    }
  }
  enc.finish();

  const std::size_t buffers = enc.buffer_starts.size();
  if (parts > buffers)
    throw Error(
        fmt::format("encode_adac: {} parts asked for but only {} buffers written "
                    "(lower words_per_buffer)",
                    parts, buffers));
  AdacEncoding result;
  result.ticks_per_ms = enc.ticks_per_ms();
  result.buffers = enc.buffers_;
  result.data_words = enc.data_words_;
  result.filler_words = enc.filler_words_;
  const std::vector<std::uint8_t> header = header_bytes(options);
  for (std::size_t p = 0; p < parts; ++p) {
    const std::size_t b0 = p * buffers / parts, b1 = (p + 1) * buffers / parts;
    const std::size_t w0 = enc.buffer_starts[b0];
    const std::size_t w1 = b1 < buffers ? enc.buffer_starts[b1] : enc.body.size();
    std::vector<std::uint8_t> bytes = header;
    bytes.reserve(header.size() + 4 * (w1 - w0));
    for (std::size_t w = w0; w < w1; ++w) put32(bytes, enc.body[w]);
    result.parts.push_back(std::move(bytes));
  }
  return result;
}

std::vector<std::uint8_t> encode_adac(const LorBatch& lors, const AdacEncodeOptions& options) {
  return std::move(encode_adac_parts(lors, options, 1).parts.front());
}

std::vector<fs::path> write_adac(const fs::path& first, const LorBatch& lors,
                                 const AdacEncodeOptions& options, std::size_t parts) {
  const std::string ext = first.extension().string();
  if (parts > 1) {
    std::string low = ext;
    for (char& c : low) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (low != ".da01")
      throw OptionError("parts", fmt::format("{} parts need a first file ending in .da01, not {}",
                                             parts, first.string()));
    if (parts > 99)
      throw OptionError("parts", fmt::format("{} parts: at most 99 (.da01..da99)", parts));
  }
  AdacEncoding enc = encode_adac_parts(lors, options, parts);
  std::vector<fs::path> paths;
  std::vector<std::unique_ptr<AtomicOutput>> outputs;
  for (std::size_t p = 0; p < parts; ++p) {
    fs::path path = first;
    if (p > 0) path.replace_extension(part_extension(ext, p + 1));
    auto out = std::make_unique<AtomicOutput>(path);
    std::ofstream file(out->temp_path(), std::ios::binary);
    file.write(reinterpret_cast<const char*>(enc.parts[p].data()),
               static_cast<std::streamsize>(enc.parts[p].size()));
    file.close();
    if (!file) throw IoError("write", path.string(), "write failed");
    paths.push_back(std::move(path));
    outputs.push_back(std::move(out));
  }
  for (auto& out : outputs) out->commit();  // only once every part is written
  return paths;
}

}  // namespace peptflow::io
