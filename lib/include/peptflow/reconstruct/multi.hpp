// peptflow/reconstruct/multi.hpp - several tracers at once: cutpoints clustered by density.
//
// For each sample of lines of response (LoRs):
//  1. cutpoints: for every pair of lines i < j of the sample (or, with max_partners = K,
//     for each line its K successors), the midpoint of the segment of closest approach,
//     kept if the two lines pass within `max_distance_mm` of each other, cross at an angle
//     of at least `min_angle_deg` and the midpoint lies inside the field of view
//     (cutpoints.hpp has the exact geometry of one pair);
//  2. density clustering: cutpoints are binned on a grid of cubic cells (`cell_mm`); cells
//     holding at least max(min_cell_points, cell_fraction x the fullest cell) cutpoints are
//     dense; 26-connected dense cells form a cluster (a grid DBSCAN); a cluster that falls
//     apart into substantial pieces at a higher density (`split_levels`) is split
//     (HDBSCAN's hierarchy, at a fraction of its cost);
//  3. one location per cluster: the lines that contributed at least max(2, vote_fraction x
//     the most) cutpoints to the cluster "vote"; their least-squares point (the Birmingham
//     fit) is refined by sigma-clipping (`clip_factor`, `clip_iterations`) (Refine::lors),
//     or the cluster's cutpoints are averaged with the same clipping (Refine::cutpoints);
//  4. clusters whose locations lie within `merge_distance_mm`, or whose fit mostly reuses
//     lines of a location already kept (`merge_shared_fraction`), are merged (a fragmented
//     cloud of one tracer); locations fitted with fewer than `used_fraction` x the lines of
//     the sample's strongest are dropped (Refine::lors); at most `tracers` clusters (the
//     ones with most cutpoints) stay.
//
// Output: one LocationBatch row per cluster: t = mean time of the lines used (ms), x, y, z
// (mm), error (mm), n_used, plus the extra column `cluster` (0, 1, ... within its sample, by
// decreasing number of cutpoints). Refine::lors: error = RMS perpendicular distance of the
// lines used, n_used = lines used (as the Birmingham method). Refine::cutpoints: error = RMS
// 3-D distance of the cutpoints used from the location, n_used = cutpoints used. Rows are
// in sample order; within a sample sorted by time, then cluster (globally sorted by time
// for non-overlapping samples of time-ordered LoRs).
//
// Works for one tracer too: on heavily corrupted data it beats the Birmingham method,
// because corrupt lines give no dense cutpoints and so no votes (docs/multi-tracer.md).
//
// Units: ms and mm, camera frame. Determinism: a sample's result depends only on its own
// lines; samples are split over threads in contiguous blocks and written in sample order,
// so the output is identical for every thread count and chunking. NaN/Inf never leak: a
// sample with non-finite values gives no location and is counted.
//
// Thread safety: multi_tracer() is reentrant; it starts and joins its own threads.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/core/cancel.hpp"

namespace peptflow::io {
template <class Batch>
class BatchReader;
template <class Batch>
class BatchWriter;
}  // namespace peptflow::io

namespace peptflow::reconstruct {

/// How a cluster becomes a location.
enum class Refine {
  lors,       ///< least-squares point of the lines voting for the cluster, sigma-clipped
  cutpoints,  ///< sigma-clipped mean of the cluster's cutpoints
};
/// "lors", "cutpoints".
std::string_view to_string(Refine r) noexcept;
/// Inverse of to_string; throws OptionError naming `option` for an unknown name.
Refine refine_from_string(std::string_view name, std::string_view option = "--refine");

/// Options of the multi-tracer reconstruction. Defaults suit the standard scene of
/// docs/reconstruction.md (blur sigma 4 mm, 600 mm separation) and its two-tracer variant.
struct MultiOptions {
  /// Expected largest number of tracers per sample: keep at most this many clusters (the
  /// ones with most cutpoints); 0 = as many as found.
  std::size_t tracers = 0;

  /// LoRs per sample (count-based samples, used when time_window_ms == 0). Pairs grow as
  /// N^2/2 (N K with max_partners = K), a tracer's cutpoints with its share of the lines:
  /// 200 gives the same temporal resolution as the Birmingham method's default and ~2000
  /// cutpoints per tracer even for two tracers; raise it (~200 per tracer) for several
  /// tracers. The last, incomplete sample is not reconstructed (as in pept). <= 4096.
  std::size_t sample_size = 200;
  /// LoRs shared by consecutive samples; < sample_size.
  std::size_t overlap = 0;
  /// > 0: samples are time windows of this length (ms) instead of LoR counts; windows start
  /// every time_window_ms - time_overlap_ms at the first LoR's time and hold the LoRs with
  /// start <= t < start + window; empty windows are skipped. A window with more than
  /// max_sample_lors lines uses max_sample_lors of them, evenly spaced (counted).
  double time_window_ms = 0.0;
  /// Overlap of consecutive time windows (ms), 0 <= time_overlap_ms < time_window_ms.
  double time_overlap_ms = 0.0;
  /// Largest number of lines a time window uses (pairs, memory and time grow as its
  /// square); <= 4096.
  std::size_t max_sample_lors = 2000;

  /// Partners per line: 0 = all pairs i < j of the sample (N (N - 1) / 2, as PEPT-ML);
  /// K > 0 = each line i is paired with lines i + 1, ..., i + K (cyclically, in the
  /// sample's order), N K pairs, when K <= (N - 1) / 2 (else all pairs). Clusters and votes
  /// need only a fraction of all pairs, so this caps time and memory for large samples at
  /// no loss of accuracy (bench_multi: K = 20 and all pairs give the same error on every
  /// scene; at 60 % corrupt LoRs used_fraction keeps the extra locations of small clusters
  /// out). Default 20: all pairs up to N = 41; for N = 200, a fifth of them.
  std::size_t max_partners = 20;
  /// Largest distance (mm) between two lines whose midpoint becomes a cutpoint. Two lines
  /// through one point, each blurred by sigma per endpoint coordinate, miss each other by
  /// about N(0, 2 sigma / sqrt(2)) along their common normal; 2 sigma keeps most true
  /// pairs. > 0.
  double max_distance_mm = 8.0;
  /// Smallest angle (degrees) between two lines for a cutpoint: near-parallel lines put
  /// their cutpoint anywhere along the lines (its error is the miss distance / sin angle).
  /// In [0, 90).
  double min_angle_deg = 5.0;
  /// Field of view for cutpoints (mm, camera frame): when `fov_set`, cutpoints outside
  /// [fov_min, fov_max] are dropped; otherwise the box is the bounding box of each
  /// sample's LoR endpoints (for parallel faces: the faces' span, between the faces).
  bool fov_set = false;
  std::array<double, 3> fov_min{0.0, 0.0, 0.0};
  std::array<double, 3> fov_max{0.0, 0.0, 0.0};

  /// Edge of the cubic clustering cells (mm): about the cutpoint cloud's spread across the
  /// camera axis (~ sigma), so a tracer's core fills a few cells. > 0.
  double cell_mm = 6.0;
  /// A cell is dense when it holds >= max(min_cell_points, cell_fraction x the fullest
  /// cell's count) cutpoints: the base level, low so that weak tracers are kept (clusters
  /// that touch at this level are separated by split_levels). min_cell_points >= 1;
  /// cell_fraction in [0, 1].
  std::size_t min_cell_points = 4;
  double cell_fraction = 0.02;
  /// Density levels, as fractions of a cluster's own fullest cell: a cluster whose cells
  /// above a level form two or more substantial pieces (each >= max(min_cluster_cutpoints,
  /// cluster_fraction x the biggest piece)) is split into them, and each piece is examined
  /// again (an HDBSCAN-like hierarchy: separates tracers whose clouds touch at the base
  /// level). Each in (0, 1], increasing; empty = no levels.
  std::vector<double> split_levels{0.1, 0.2, 0.4};
  /// A cluster needs >= max(min_cluster_cutpoints, cluster_fraction x the largest
  /// cluster's count) cutpoints; smaller ones are noise. Cutpoints grow as the square of a
  /// tracer's lines (and a weaker cloud is less dense too), so 0.02 keeps tracers down to
  /// ~1/3–1/5 of the strongest one's activity (a third: found in every sample in tests).
  std::size_t min_cluster_cutpoints = 10;
  double cluster_fraction = 0.02;

  /// How a cluster becomes a location.
  Refine refine = Refine::lors;
  /// A line votes for a cluster when it gave >= max(2, vote_fraction x the most any line
  /// gave) of the cluster's cutpoints. In [0, 1].
  double vote_fraction = 0.1;
  /// Sigma clipping: drop lines (or cutpoints) further than clip_factor x the RMS distance
  /// from the current location, refit; at most clip_iterations times (stops earlier when
  /// nothing is dropped; distances below 1e-6 mm are never clipped). clip_factor > 0.
  double clip_factor = 2.5;
  std::size_t clip_iterations = 4;
  /// Fewest lines (Refine::lors, >= 2) or cutpoints (Refine::cutpoints) in a location.
  std::size_t min_used = 5;
  /// Refine::lors: a location needs >= used_fraction x the lines of the sample's strongest
  /// location (the most lines used); weaker ones are fragments of a tracer's cloud or
  /// chance crossings of corrupt lines (5-10 lines against ~80 at 60 % corrupt LoRs), and
  /// are dropped (counted). A tracer's lines grow as its activity, so 0.15 keeps tracers
  /// down to ~1/5 of the strongest one's activity, as cluster_fraction does (cutpoints
  /// grow as the square). In [0, 1]; 0 = off.
  double used_fraction = 0.15;
  /// Clusters whose locations are closer than this (mm) are one tracer: the one with more
  /// cutpoints is kept. >= 0.
  double merge_distance_mm = 20.0;
  /// Refine::lors: a cluster whose fit shares more than this fraction of its lines with
  /// locations already kept is a fragment of them (merged), however far its point lies
  /// (fragments along the camera axis can refine > merge_distance_mm away). In [0, 1];
  /// 1 = off.
  double merge_shared_fraction = 0.5;
  /// LoRs shorter than this (mm) have no direction: they are left out (counted).
  double min_lor_length_mm = 1e-6;

  /// Worker threads; 0 = all the cores this process may use (peptflow::available_cores()).
  std::size_t threads = 0;
  /// Streaming (multi_tracer_stream): LoRs asked of the reader per call.
  /// 8192 rows (458 KB) are reused chunk after chunk while they are still in the cache; a
  /// first touch of fresh memory costs ~10 us a 4 KiB page on a VM (65536-row chunks
  /// made a 10^5-LoR run touch all its 5.6 MB anew).
  std::size_t chunk_rows = std::size_t{1} << 13;
  /// Streaming: polled before every chunk; once set, multi_tracer_stream() throws
  /// Cancelled (core/cancel.hpp). Not part of to_string(): it does not change the output.
  CancelFlag cancel = nullptr;

  /// Throws OptionError naming the first invalid option.
  void validate() const;
  /// The options as one line of text (for provenance).
  std::string to_string() const;
};

/// What a multi-tracer reconstruction did. Counts add up over chunks (operator+=).
struct MultiSummary {
  std::uint64_t lors = 0;                     ///< LoRs in the input
  std::uint64_t samples = 0;                  ///< samples processed
  std::uint64_t samples_without_cluster = 0;  ///< samples that gave no location
  std::uint64_t samples_non_finite = 0;       ///< samples skipped: NaN or Inf in their LoRs
  std::uint64_t samples_subsampled = 0;       ///< time windows above max_sample_lors
  std::uint64_t zero_length_lors = 0;         ///< lines left out: shorter than min_lor_length_mm
  std::uint64_t pairs = 0;                    ///< line pairs tested
  std::uint64_t cutpoints = 0;                ///< cutpoints kept (distance, angle, field of view)
  std::uint64_t clusters_found = 0;           ///< clusters above the size thresholds
  std::uint64_t clusters_merged = 0;          ///< clusters merged into a nearby one
  std::uint64_t clusters_dropped = 0;         ///< clusters beyond `tracers`
  std::uint64_t clusters_failed = 0;          ///< clusters whose fit failed (too few, parallel)
  std::uint64_t clusters_weak = 0;  ///< locations below used_fraction of the strongest, dropped
  std::uint64_t locations = 0;      ///< rows written
  /// Samples by number of locations they gave: [0], [1], ..., [7] = 7 or more.
  std::array<std::uint64_t, 8> samples_by_locations{};

  MultiSummary& operator+=(const MultiSummary& other) noexcept;
  /// One line: "samples S, locations L, ...".
  std::string brief() const;
};

/// Reconstructs the tracer locations of every complete sample of `lors` (in memory; a
/// view, so a LorBatch or any row-major (n, 7) buffer is read in place without a copy).
/// Samples are cut from the whole batch, so a sample is never split. Throws OptionError
/// for invalid options; for time windows, InputError when times decrease or are not finite.
/// `summary` (optional) receives the counts.
LocationBatch multi_tracer(LorView lors, const MultiOptions& options,
                           MultiSummary* summary = nullptr);

/// The same over a stream: reads `reader` in chunks of options.chunk_rows, keeps the lines
/// of samples not yet complete, writes the locations of each complete sample in order. The
/// output equals multi_tracer() on the whole recording for every chunk size and thread
/// count. Memory: one chunk plus one sample. Stores the summary as writer attributes
/// (`multi_samples`, `multi_locations`, `multi_options`, ...) but does not commit.
MultiSummary multi_tracer_stream(io::BatchReader<LorBatch>& reader,
                                 io::BatchWriter<LocationBatch>& writer,
                                 const MultiOptions& options);

}  // namespace peptflow::reconstruct
