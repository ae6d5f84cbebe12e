// peptflow/sim/simulator.hpp - a stream of synthetic LoRs and the ground truth behind them.
//
//     peptflow::sim::Scene scene{{peptflow::sim::Tracer{peptflow::sim::Circle{}}}};
//     peptflow::sim::SimulationOptions options;   // standard camera, seed 1
//     options.duration_ms = 10'000;
//     peptflow::sim::Simulator sim(scene, options);
//     peptflow::LorBatch lors;
//     while (sim.next(lors, 1 << 16)) { ... }
//
// The LoRs (camera.hpp for the frame and the physics) come in time order with one extra
// column, `origin`: k >= 1 for a true LoR of tracer k (1-based position in the scene),
// -k for a LoR of tracer k with one photon scattered, 0 for a random coincidence. So an
// oracle fit uses the rows with origin > 0.
//
// Time: emissions form a Poisson process. The time axis is cut into slices of fixed
// length (a function of the options only: about 4096 candidate emissions each); slice s
// draws its numbers from Rng(seed, s) and starts its own Poisson process at its start
// (exact, because the process is memoryless). Consequences:
//   - same options and seed -> the same rows, bit for bit, whatever chunk sizes next()
//     is called with (no std:: distributions are used, see random.hpp);
//   - memory stays bounded: 10^9 LoRs are generated on the fly;
//   - the first N rows of a stream do not depend on max_lors or duration_ms;
//   - with threads > 1 the slices are generated in parallel, giving the same rows.
//
// Thread safety: a Simulator is used by one thread at a time (with options.threads > 1
// it runs threads - 1 worker threads, started by the first next()).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/sim/camera.hpp"
#include "peptflow/sim/scene.hpp"

namespace peptflow::sim {

/// Name of the LoR extra column that labels each LoR's origin (see the file comment).
inline constexpr const char* kOriginColumn = "origin";

/// How to run a simulation.
struct SimulationOptions {
  CameraOptions camera;
  /// Seed of every random number; same seed, same rows.
  std::uint64_t seed = 1;
  /// Stop at this time (ms): no LoR has t >= duration_ms. Unset: no time limit.
  std::optional<double> duration_ms;
  /// Stop after this many LoRs. Unset: no count limit. With neither limit the stream is
  /// endless (the caller stops reading).
  std::optional<std::uint64_t> max_lors;
  /// Threads that generate time slices in parallel (>= 1): the calling thread (inside
  /// next(), between handing out slices) and threads - 1 workers. The rows do not depend
  /// on it.
  unsigned threads = 1;

  /// Validates the camera and the limits; throws OptionError naming the option.
  void validate() const;
};

/// What the simulation has produced so far.
struct SimulationSummary {
  /// Emissions tried (lines in the sampling cone) + randoms, up to the last LoR handed out
  /// (with threads > 1, candidates after the last LoR before a limit are not counted).
  std::uint64_t candidates = 0;
  std::uint64_t true_lors = 0;
  std::uint64_t scattered_lors = 0;
  std::uint64_t random_lors = 0;
  double time_ms = 0.0;  ///< time the stream has reached
  std::uint64_t lors() const noexcept { return true_lors + scattered_lors + random_lors; }
};

/// Generates the LoR stream of a scene seen by the camera, in chunks.
class Simulator {
 public:
  /// Validates `scene` (against the camera) and `options`; throws OptionError.
  Simulator(Scene scene, SimulationOptions options);
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) noexcept;

  /// Replaces `out` with the next LoRs (at most max_rows >= 1, columns t..z2 and
  /// `origin`). Returns false, with `out` empty, when a limit is reached. Throws Error if
  /// no time limit is set and 10^8 emissions in a row gave no LoR (the tracers have left
  /// the field of view for good and there are no randoms).
  bool next(LorBatch& out, std::size_t max_rows);

  const SimulationSummary& summary() const noexcept;
  const Scene& scene() const noexcept;
  const SimulationOptions& options() const noexcept;

  /// Emission rate (pairs per ms, all directions) of all tracers together that gives the
  /// configured rate at the reference state.
  double emission_rate_per_ms() const noexcept;
  /// Rate of random coincidences (per ms).
  double random_rate_per_ms() const noexcept;
  /// Expected recorded rate (LoRs per ms) with the tracers at these positions (one per
  /// tracer): randoms + sum of each tracer's share x acceptance (geometric rate model;
  /// ignores positron range), or the configured rate (constant rate model).
  double expected_rate_per_ms(const std::vector<Eigen::Vector3d>& positions) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// How densely to sample the ground truth.
struct TruthOptions {
  /// Interval between truth samples (ms): rows at t = 0, interval, 2 interval, ...
  double interval_ms = 1.0;
  /// Last time to sample (ms, inclusive).
  double end_ms = 0.0;
  /// Throws OptionError naming the field.
  void validate() const;
};

/// The true positions of a scene's tracers as a location stream: for every sample time,
/// one row per tracer in scene order: t, x, y, z, error = 0, n_used = 0 and the extra
/// columns `tracer` (1-based id), `vx`, `vy`, `vz` (mm/ms).
class TruthStream {
 public:
  TruthStream(Scene scene, TruthOptions options);
  /// Replaces `out` with the next rows (at most max_rows >= 1); false, `out` empty, at the end.
  bool next(LocationBatch& out, std::size_t max_rows);

 private:
  Scene scene_;
  TruthOptions options_;
  std::uint64_t step_ = 0;
  std::size_t tracer_ = 0;
};

/// The whole truth in memory (small scenes and tests).
LocationBatch sample_truth(const Scene& scene, const TruthOptions& options);

}  // namespace peptflow::sim
