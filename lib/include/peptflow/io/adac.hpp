// peptflow/io/adac.hpp - ADAC Forte binary list mode (*.da01, *.da02, ...).
//
// Layout, frame and calibration: docs/formats-adac.md. No public sample file exists; the
// reader is written from the layout description and tested against encode_adac(), which
// writes the same layout independently.
//
// Frame (the same as the Birmingham text format): head A is face 1 at z1 = 0, head B is
// face 2 at z2 = separation (the header's int32, mm); x and y are 0.59 mm units as decoded,
// head B's y = 0.59 (1024 - v); no y flip. pept's reader instead gives z1 = -10 mm,
// z2 = separation + 10 mm and y -> 600 - y on both heads.
//
// Time: ms from the first data word of the recording (part 1), from the 8-bit tick tags
// and a least-squares calibration of ticks per ms against the buffers' CPU times over the
// whole recording (all parts).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/io/reader.hpp"

namespace peptflow::io {

/// `first` plus the parts after it in its folder: x.da01 (or x.da01_00, x.da01_01) brings
/// in x.da01_01, x.da01_02, ..., x.da02, x.da02_01, ... in order of (NN, MM), the plain
/// .daNN before its _MM parts (names as found, any case of "da"). A gap (x.da03 without
/// x.da02, x.da01_03 without x.da01_02) is an InputError naming the part after it and the
/// one missing. Any other path (x.da02, x.da01_02, x.dat, a missing file) is returned
/// alone. Lists the folder; opens no file.
std::vector<std::filesystem::path> adac_parts(const std::filesystem::path& first);

/// Opens the parts of one ADAC recording, read in order as one stream with continuous time
/// (ticks, tags and half-built events carry over from one part to the next).
///
/// At open time every part's header is checked and a first streaming pass over all words
/// calibrates the clock, so that every InputError (short file, bad separation, missing
/// buffer marker, trailing partial word, CPU time running backwards, fewer than two
/// buffers, unusable slope) is thrown here, before any row is delivered. Memory is a fixed
/// 1 MiB block per pass, whatever the file size. info().attributes holds
/// "adac_ticks_per_ms", "adac_buffers", "adac_gantry_angle". counters() accounts for every
/// data word (see docs/formats-adac.md). Throws IoError if a part cannot be read.
std::unique_ptr<LorReader> open_adac(const std::vector<std::filesystem::path>& parts);

/// What open_adac(parts)->info() would say, from the headers alone (no pass over the
/// words, so no "adac_ticks_per_ms"/"adac_buffers" attributes): cheap for a 10 GB
/// recording. Checks every part's header as open_adac does (short file, partial word,
/// separation, marker at byte 1008, same separation in every part).
SourceInfo probe_adac(const std::vector<std::filesystem::path>& parts);

/// How encode_adac() lays out LoRs.
struct AdacEncodeOptions {
  /// Written as the head separation (int32, mm): a whole number in (0, 10000]. The LoRs
  /// must have z1 = 0 and z2 = separation_mm (the reader's frame).
  double separation_mm = 600.0;
  std::int32_t gantry_angle = 0;
  /// Acquisition text, at most 1000 bytes, no NUL (padded with NULs to 1000 bytes).
  std::string header_text;
  /// Acquisition clock ticks per ms, >= 1; 0 chooses 1000 (a 1 us tick).
  double ticks_per_ms = 0;
  /// A new buffer starts after at least this many words, at the first word boundary after
  /// that where the tick count reaches a whole CPU millisecond (so the CPU times are exact);
  /// 0 chooses 4096.
  std::uint32_t words_per_buffer = 0;
  /// CPU time (ms) of the first buffer.
  std::uint32_t start_cpu_ms = 0;
  /// Time tag of the first data word (0..255).
  std::uint32_t first_tag = 0;
  /// 0: the bits the layout leaves unused (0-4, 6) or drops (15, 17, 20; 22 in Y words)
  /// are written as 0. Otherwise they are filled from a generator seeded with this value,
  /// which a reader must ignore.
  std::uint64_t noise_seed = 0;

  /// Throws OptionError naming the first bad option.
  void validate() const;
};

/// What encode_adac_parts() wrote.
struct AdacEncoding {
  /// The files' bytes, in order (one element per part).
  std::vector<std::vector<std::uint8_t>> parts;
  double ticks_per_ms = 0;
  std::uint64_t buffers = 0;       ///< buffer starts (marker + CPU time pairs), all parts
  std::uint64_t data_words = 0;    ///< words that are not marker or CPU time
  std::uint64_t filler_words = 0;  ///< data words with neither X nor Y (time padding)
};

/// Encodes LoRs (t in ms, non-decreasing, >= 0; x1, y1, x2 in [0, 603.57] mm; y2 in
/// [0.59, 604.16] mm; quantised to 0.59 mm) into the ADAC layout, split into `parts` files
/// at buffer boundaries (as equal as possible; each part starts with the header and a
/// buffer). Each LoR is four words at the LoR's tick: first X word (pair bit 0) of head A
/// for even rows, of head B for odd rows, then that head's Y word, then the other head's
/// X word (pair bit 1) and Y word. Gaps of 130 ticks or more are padded with filler words.
/// Always at least two buffers (a last one after the final word if needed).
/// Throws OptionError for bad options or `parts` = 0, peptflow::Error naming the row for a
/// LoR outside the layout's range, or more parts than buffers.
AdacEncoding encode_adac_parts(const LorBatch& lors, const AdacEncodeOptions& options,
                               std::size_t parts);

/// Encodes LoRs into the bytes of one ADAC list-mode file (encode_adac_parts with 1 part).
std::vector<std::uint8_t> encode_adac(const LorBatch& lors, const AdacEncodeOptions& options);

/// Writes LoRs as an ADAC recording of `parts` files: `first` and, for several parts, the
/// names with the next .daNN numbers (`first` must then end in .da01). Each file appears
/// whole or not at all (AtomicOutput). Returns the paths written. Throws as
/// encode_adac_parts, and IoError.
std::vector<std::filesystem::path> write_adac(const std::filesystem::path& first,
                                              const LorBatch& lors,
                                              const AdacEncodeOptions& options,
                                              std::size_t parts = 1);

}  // namespace peptflow::io
