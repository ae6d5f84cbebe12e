// peptflow/io/adac.hpp - ADAC Forte binary list mode (*.da01, *.da02, ...).
//
// Layout: docs/formats.md and ../shared/formats/adac-forte.md. No public sample exists;
// the reader is tested against encode_adac(), which writes the same layout.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/io/reader.hpp"

namespace peptflow::io {

/// `first` plus the consecutive parts after it that exist (x.da01 -> x.da01, x.da02, ...).
/// A path that does not end in .daNN is returned alone.
std::vector<std::filesystem::path> adac_parts(const std::filesystem::path& first);

/// Opens the parts of one ADAC recording, read in order as one stream with continuous time.
std::unique_ptr<LorReader> open_adac(const std::vector<std::filesystem::path>& parts);

/// How encode_adac() lays out synthetic LoRs.
struct AdacEncodeOptions {
  double separation_mm = 600.0;  ///< written as the head separation (int32, mm)
  std::int32_t gantry_angle = 0;
  std::string header_text;  ///< up to 1000 bytes of acquisition text
  double ticks_per_ms = 0;  ///< 0: chosen by the encoder
  std::uint32_t words_per_buffer = 0;  ///< 0: chosen by the encoder
  std::uint32_t start_cpu_ms = 0;
};

/// Encodes LoRs into ADAC list-mode bytes (coordinates quantised to 0.59 mm).
std::vector<std::uint8_t> encode_adac(const LorBatch& lors, const AdacEncodeOptions& options);

}  // namespace peptflow::io
