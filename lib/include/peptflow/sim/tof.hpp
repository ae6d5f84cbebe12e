// peptflow/sim/tof.hpp - time of flight for simulated LoRs.
//
// A time-of-flight camera stamps both ends of a LoR; their difference t2 - t1 places the
// annihilation along the line (core/tof.hpp). add_time_of_flight() gives the LoRs of the
// Simulator (columns t..z2 and origin) the column tof_dt = t2 - t1 (ms) that such a camera
// with coincidence timing resolution `fwhm_ps` would record:
// - a tracer's LoR (origin != 0, true or scattered): the time difference of photons from
//   the tracer's position at t, projected on the recorded line, plus Gaussian timing noise
//   (sigma = fwhm / 2.3548). For a scattered LoR the photon's detour is not modelled: its
//   ToF point is the tracer's projection on the line it was recorded on.
// - a random coincidence (origin 0): two unrelated photons, a point uniform along the line
//   plus the same noise.
// Positron range is not modelled in the times (the tracer's position stands for the
// annihilation point: a sub-millimetre difference against the >= 1.5 mm of 10 ps).
//
// Deterministic: row i's noise depends only on (seed, first_row + i), so chunks of any size
// give the same column. Units: ms, mm, ps as named.
#pragma once

#include <cstdint>

#include "peptflow/core/batch.hpp"
#include "peptflow/sim/scene.hpp"

namespace peptflow::sim {

/// The timing of a simulated time-of-flight camera.
struct TofOptions {
  /// Coincidence timing resolution: FWHM of the recorded t2 - t1 (ps); > 0. Current
  /// clinical PET: 200-600 ps; the best laboratory detectors: some 30 ps.
  double fwhm_ps = 200.0;
  /// Seed of the timing noise (independent of the simulation's seed).
  std::uint64_t seed = 1;

  /// Throws OptionError naming fwhm_ps if it is not in (0, 10^6].
  void validate() const;
};

/// Adds (or overwrites) the column tof_dt of `lors`, whose rows are the simulator's rows
/// first_row, first_row + 1, ... (for the noise stream). Needs the column `origin`; throws
/// OptionError ("origin") without it, or for an origin that names no tracer of `scene`.
void add_time_of_flight(LorBatch& lors, const Scene& scene, const TofOptions& options,
                        std::uint64_t first_row);

}  // namespace peptflow::sim
