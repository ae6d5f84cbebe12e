// peptflow/io/gate.hpp - GATE (Geant4 Application for Tomographic Emission) coincidences.
//
// GATE's ASCII coincidence output (`*Coincidences.dat`) has one coincidence per line, the
// two singles one after the other, blank separated, no header. Two forms are read:
//   - masked, 8 columns: `t1 x1 y1 z1 t2 x2 y2 z2` (a coincidence mask keeping each
//     single's time and global position);
//   - full (GATE's documented column order, GateCoincidenceDigi): per single run id,
//     event id, source id, source x y z, time, energy, global x y z, the volume ids (as
//     many as the system has levels), Compton and Rayleigh counts, scanner axial and
//     angular position; both halves have the same length, so the row splits in two and the
//     time and position are columns 7 and 9-11 of each half.
// Times are seconds in GATE and ms in peptflow (t = 1000 t1); positions are mm in both.
// Layout and frames: docs/formats-gate.md.
#pragma once

#include <filesystem>
#include <memory>
#include <string_view>

#include "peptflow/io/gate_options.hpp"
#include "peptflow/io/reader.hpp"

namespace peptflow::io {

/// Opens a GATE ASCII coincidence file as LoRs (t = time of the first single, ms; endpoints
/// the two singles' global positions, mapped by `axes`). info().attributes: "gate_columns"
/// (8 or the full width), "gate_axes". A short last row is dropped and counted. Rows whose
/// width differs from the first row's are an InputError naming the line.
std::unique_ptr<LorReader> open_gate(const std::filesystem::path& path, const GateAxes& axes = {});
/// Info of a GATE file from its first row.
SourceInfo probe_gate(const std::filesystem::path& path, const GateAxes& axes = {});

/// True if `first_line` (the first non-blank line of a text file) is a row of GATE
/// coincidences: only numbers, 8 of them, or an even number of at least 34.
bool looks_like_gate_row(std::string_view first_line);

}  // namespace peptflow::io
