// peptflow/io/ecat.hpp - Siemens ECAT HR++ (ECAT 966 / EXACT 3D) list mode, `PREFIX_N.lm`.
//
// The PEPT Cape Town camera. No real `.lm` file was available when this reader was written:
// it follows the public description of the format in the STIR reconstruction library and is
// tested only against encode_ecat(), written from the same description. Layout, frame and
// how to find the orientation: docs/formats-ecat.md.
//
// 4-byte big-endian records, no header. Bit 31 set: a time mark, bits 0..26 the ms since the
// start of the scan. Bit 31 clear: a coincidence (966 layout): bits 0..8 view, 9..17 bin,
// 18 random (delayed window), 19..21 / 22..24 detector in block A / B, 25..27 / 28..30 block
// ring A / B. Events take the ms of the last time mark before them (ties, not spread).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/io/ecat_options.hpp"
#include "peptflow/io/reader.hpp"

namespace peptflow::io {

/// `first` plus the consecutive parts after it that exist (x_1.lm -> x_1.lm, x_2.lm, ...,
/// up to the first missing number). Any other path is returned alone. Opens nothing.
std::vector<std::filesystem::path> ecat_parts(const std::filesystem::path& first);

/// Opens the parts of one HR++ recording, read in order as one stream (time marks carry the
/// time across parts). Memory is a fixed block whatever the file size. counters(): every
/// record is a time mark, a LoR, or counted by why it was skipped ("events: random
/// (delayed)", "events: before the first time mark", "events: ring out of range", "events:
/// bin out of range", "events: view out of range"). A part whose size is not a whole number
/// of records, or a time mark going backwards, is an InputError naming the part and byte.
std::unique_ptr<LorReader> open_ecat(const std::vector<std::filesystem::path>& parts,
                                     const EcatOptions& options = {});
/// Info of an HR++ recording from the sizes of its parts (declared_rows is not known).
SourceInfo probe_ecat(const std::vector<std::filesystem::path>& parts,
                      const EcatOptions& options = {});

/// The ring endpoint (x, y, z in mm, ring frame rotated by options.rotation_deg) of
/// detector `detector` in ring `ring`.
std::array<double, 3> ecat_endpoint(std::uint32_t detector, std::uint32_t ring,
                                    const EcatOptions& options = {});

/// Encodes LoRs whose endpoints lie on the ring (as ecat_endpoint places them; each is
/// snapped to the nearest detector and ring) into HR++ records: a time mark for every
/// whole ms from floor(t of the first LoR), events after the mark of their ms. `randoms`
/// (optional, one flag per LoR) sets the random bit. For tests: the reader's inverse.
/// Throws peptflow::Error naming the row for a LoR outside the rings or the bins.
std::vector<std::uint8_t> encode_ecat(const LorBatch& lors, const EcatOptions& options = {},
                                      const std::vector<bool>& randoms = {});

}  // namespace peptflow::io
