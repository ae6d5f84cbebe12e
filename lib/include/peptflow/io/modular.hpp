// peptflow/io/modular.hpp - Birmingham modular positron camera list mode (experimental).
//
// No public file of this camera exists. The layout is the one the decoder of the Python
// `pept` library (marked beta there) assumes; everything the file does not say (tick
// length, where the modules stand) is an option. Layout and frame: docs/formats-modular.md.
//
// 1000 bytes of header, then 32-bit little-endian words. 0xFACEFACE starts a buffer and
// the two words after it are skipped. A data word w: w1 = reverse16(w & 0xFFFF),
// w2 = reverse16(w >> 16); tag w2 & 0xF; module pair w1 & 0x3F (1..28); blocks, segments,
// planes and board from the other bits (modular.cpp). The marker itself decodes to module
// pair 31, so no valid data word can be taken for it.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "peptflow/io/modular_options.hpp"
#include "peptflow/io/reader.hpp"

namespace peptflow::io {

/// Opens a modular-camera file. Throws OptionError for missing options (tick length,
/// geometry), InputError naming the file and byte for a short header, no marker at byte
/// 1000, or a partial word at the end. counters(): "records: buffer markers",
/// "words: invalid module pair" (0 or above 28), "events: bucket without geometry";
/// every other data word is one LoR. Memory is a fixed block whatever the file size.
std::unique_ptr<LorReader> open_modular(const std::filesystem::path& path,
                                        const ModularOptions& options);
/// Info from the header alone (checks the header and marker as open_modular does; the
/// options are not needed). attributes: "modular_words".
SourceInfo probe_modular(const std::filesystem::path& path);

/// The crystal at (block 0..3, segment 0..7, plane 0..3) of `bucket`, or nothing if the
/// options give that bucket no geometry.
std::optional<std::array<double, 3>> modular_crystal(std::uint32_t bucket, std::uint32_t block,
                                                     std::uint32_t segment, std::uint32_t plane,
                                                     const ModularOptions& options);

/// The pair of buckets of module pair 1..28 on board 0..3 (pept's table; board 1 adds 16
/// to bucket B, board 2 to bucket A, board 3 to both).
std::array<std::uint32_t, 2> modular_buckets(std::uint32_t module_pair, std::uint32_t board);

/// Reads a geometry file: one bucket per line, "bucket ox oy oz ux uy uz vx vy vz" (mm;
/// axes are normalised), blank lines and '#' comments ignored. Throws InputError naming
/// the line for a bad row, a bucket outside 0..31, a zero axis or a bucket given twice.
std::vector<ModularBucket> read_modular_geometry(const std::filesystem::path& path);

/// The one set-up pept's decoder knows (faces at +-250 mm; docs/formats-modular.md): an
/// example, not a default.
std::vector<ModularBucket> modular_pept_geometry();

/// One coincidence for encode_modular (the reader's inverse, for tests).
struct ModularEvent {
  std::uint64_t tick = 0;  ///< even, non-decreasing
  std::uint32_t module_pair = 1, board = 0;
  std::uint32_t block_a = 0, block_b = 0, segment_a = 0, segment_b = 0, plane_a = 0, plane_b = 0;
};

/// Bytes of a modular-camera file: `header_text` padded with NULs to 1000 bytes, a marker
/// and two zero words every `words_per_buffer` data words (and first), the events. A gap
/// of more than 30 ticks is filled with words of module pair 0 (the reader counts them as
/// invalid). Throws peptflow::Error naming the event for an odd or backward tick or a
/// field out of range.
std::vector<std::uint8_t> encode_modular(const std::vector<ModularEvent>& events,
                                         const std::string& header_text = {},
                                         std::size_t words_per_buffer = 4096);

}  // namespace peptflow::io
