// Birmingham modular positron camera list mode: the reader (see peptflow/io/modular.hpp and
// docs/formats-modular.md). Written from the layout pept's beta decoder assumes; no real
// file was seen.
#include "peptflow/io/modular.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "io/word_blocks.hpp"
#include "modular_layout.hpp"
#include "peptflow/core/error.hpp"

namespace peptflow::io {

namespace fs = std::filesystem;

namespace {

std::uint32_t little_endian(const unsigned char* p) {
  return std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) |
         (std::uint32_t{p[3]} << 24);
}

/// The header as provenance: its text up to the first NUL if every byte is printable.
std::string header_text(const unsigned char* h, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n && h[i] != 0; ++i) {
    const unsigned char c = h[i];
    if (c < 0x20 && c != '\n' && c != '\r' && c != '\t') return {};
    if (c >= 0x7F) return {};
    s.push_back(static_cast<char>(c));
  }
  while (!s.empty() && (s.back() == ' ' || s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

class ModularReader final : public LorReader {
 public:
  ModularReader(const fs::path& path, const ModularOptions& options) : o_(options) {
    info_ = probe_modular(path);  // a damaged file is reported even without options
    try {
      o_.validate();
    } catch (const OptionError& e) {
      throw OptionError(e.option(), fmt::format("{} (for the modular-camera file {})", e.reason(),
                                                path.string()));
    }
    for (const auto& b : o_.buckets) {
      known_[b.bucket] = true;
      placed_[b.bucket] = b;
    }
    words_ = std::make_unique<detail::WordBlocks>(path, modular::kHeaderBytes);
  }

  const SourceInfo& info() const noexcept override { return info_; }
  ReadCounters counters() const override { return counters_; }

  bool next(LorBatch& out, std::size_t max_rows) override {
    out.clear();
    if (max_rows == 0) max_rows = 1;
    out.reserve(max_rows);
    while (out.size() < max_rows) {
      const unsigned char* p = words_->next_word();
      if (!p) {
        if (skip_ > 0) counters_["records: buffer start cut short at the end"] += 1;
        skip_ = 0;
        break;
      }
      const std::uint32_t w = little_endian(p);
      if (w == modular::kMarker) {
        counters_["records: buffer markers"] += 1;
        skip_ = 2;
      } else if (skip_ > 0) {
        --skip_;  // the two undocumented words after a marker
      } else {
        word(w, out);
      }
    }
    return !out.empty();
  }

 private:
  void word(std::uint32_t w, LorBatch& out) {
    const modular::Word d = modular::decode(w);
    if (!started_) {
      started_ = true;
      tag_ = d.tag;
    }
    ticks_ += 2 * ((d.tag - tag_) & 0xFu);
    tag_ = d.tag;
    if (d.module_pair < 1 || d.module_pair > 28) {
      counters_["words: invalid module pair"] += 1;
      return;
    }
    const auto [ba, bb] = modular_buckets(d.module_pair, d.board);
    if (!known_[ba] || !known_[bb]) {
      counters_["events: bucket without geometry"] += 1;
      return;
    }
    const auto pa = modular::place(placed_[ba], d.block_a, d.segment_a, d.plane_a, o_);
    const auto pb = modular::place(placed_[bb], d.block_b, d.segment_b, d.plane_b, o_);
    out.push_back(
        {static_cast<double>(ticks_) * o_.tick_ms, pa[0], pa[1], pa[2], pb[0], pb[1], pb[2]});
  }

  ModularOptions o_;
  SourceInfo info_;
  std::array<bool, 32> known_{};
  std::array<ModularBucket, 32> placed_{};
  std::unique_ptr<detail::WordBlocks> words_;
  int skip_ = 0;
  bool started_ = false;
  std::uint32_t tag_ = 0;
  std::uint64_t ticks_ = 0;
  ReadCounters counters_;
};

}  // namespace

std::array<std::uint32_t, 2> modular_buckets(std::uint32_t module_pair, std::uint32_t board) {
  if (module_pair < 1 || module_pair > 28 || board > 3)
    throw Error(fmt::format("modular_buckets: module pair {} board {} is not in 1..28, 0..3",
                            module_pair, board));
  const std::uint32_t p = module_pair - 1;
  std::uint32_t a = p / 7, b = a + 5 + p % 7;
  if (board == 1 || board == 3) b += 16;
  if (board == 2 || board == 3) a += 16;
  return {a, b};
}

std::optional<std::array<double, 3>> modular_crystal(std::uint32_t bucket, std::uint32_t block,
                                                     std::uint32_t segment, std::uint32_t plane,
                                                     const ModularOptions& options) {
  for (const auto& b : options.buckets)
    if (b.bucket == bucket) return modular::place(b, block, segment, plane, options);
  return std::nullopt;
}

SourceInfo probe_modular(const fs::path& path) {
  std::FILE* f = std::fopen(path.string().c_str(), "rb");
  if (!f) throw IoError("open", path.string(), std::strerror(errno));
  std::array<unsigned char, modular::kHeaderBytes + 4> head{};
  const std::size_t n = std::fread(head.data(), 1, head.size(), f);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw IoError("read", path.string(), std::strerror(errno));
  if (n < head.size())
    throw InputError::at_byte(path.string(), n,
                              fmt::format("the file ends after {} bytes: a modular-camera file "
                                          "has a {}-byte header and then a buffer marker",
                                          n, modular::kHeaderBytes));
  const std::uint32_t marker = little_endian(&head[modular::kHeaderBytes]);
  if (marker != modular::kMarker)
    throw InputError::at_byte(path.string(), modular::kHeaderBytes,
                              fmt::format("expected the buffer marker 0xFACEFACE after the "
                                          "header, found 0x{:08X}",
                                          marker));
  std::error_code ec;
  const std::uint64_t size = fs::file_size(path, ec);
  if (ec) throw IoError("read", path.string(), ec.message());
  const std::uint64_t words = (size - modular::kHeaderBytes) / 4;
  if ((size - modular::kHeaderBytes) % 4 != 0)
    throw InputError::at_byte(path.string(), modular::kHeaderBytes + 4 * words,
                              "a partial word at the end (words are 4 bytes)");
  SourceInfo info;
  info.format = Format::modular;
  info.kind = DataKind::lors;
  info.paths = {path};
  info.columns.assign(LorBatch::column_names.begin(), LorBatch::column_names.end());
  info.header_text = header_text(head.data(), modular::kHeaderBytes);
  if (info.header_text.empty() && head[0] != 0)
    info.attributes["modular_header"] = "not printable text (not kept)";
  info.attributes["modular_words"] = std::to_string(words);
  return info;
}

std::unique_ptr<LorReader> open_modular(const fs::path& path, const ModularOptions& options) {
  return std::make_unique<ModularReader>(path, options);
}

}  // namespace peptflow::io
