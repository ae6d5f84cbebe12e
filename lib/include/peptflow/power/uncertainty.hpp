// peptflow/power/uncertainty.hpp - standard errors that cover: memory-length time blocks,
// the jackknife over physical tracers, t quantiles with effective degrees of freedom.
//
// Why: PEPT and DEM samples are correlated for as long as a tracer keeps to its layer of
// the charge, which is several revolutions (docs/power.md, "Standard errors"). Time blocks
// shorter than that memory give standard errors that are too small, and a class seen
// through a few tracers has few independent repeats, so the 95 % interval needs a Student-t
// quantile, not 2. Three sources of a class's standard error, in this order:
//   1. blocks: sd(block values)/sqrt(B) with B - 1 degrees of freedom, the blocks being at
//      least kMemoryBlocks memory times long (memory_time_ms, block_length_ms);
//   2. tracers: the jackknife over the class's physical tracers (at least 3), or over up to
//      kJackknifeGroups groups of them, with n - 1 degrees of freedom;
//   3. with three or more tracers the jackknife is reported (independent repeats whatever the
//      memory; taking the larger of it and the blocks' would over-cover), else the blocks'.
//      Fewer than two blocks and fewer than three tracers: the error is "not determined"
//      (Estimate::determined = false, never a 0 W error), and the report says why.
// Sums of classes combine in quadrature with Welch-Satterthwaite degrees of freedom; two
// powers agree when |P1 - P2| < t_{0.975, nu} sqrt(se1^2 + se2^2).
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/power/estimators.hpp"

namespace peptflow::power {

/// Blocks are at least this many memory times long: adjacent block means of a memory that
/// decays exponentially are then correlated by about 1/(2 kMemoryBlocks) (docs/power.md).
inline constexpr double kMemoryBlocks = 4.0;
/// The jackknife deletes one of at most this many groups of tracers (tracer rank mod G).
inline constexpr std::size_t kJackknifeGroups = 32;

/// Two-sided Student-t quantile: t with P(|T_dof| <= t) = level (e.g. 0.95 -> 2.262 for
/// 9 degrees of freedom). dof > 0, may be fractional (Welch-Satterthwaite); dof = infinity
/// gives the normal quantile (1.960). Throws OptionError for level outside (0, 1) or dof <= 0.
double t_quantile(double level, double dof);

/// Half-width of the 95 % interval of an estimate: t_{0.975, dof} stderr (NaN if the error is
/// not determined).
double interval95_w(const Estimate& e);

/// Welch-Satterthwaite degrees of freedom of a sum of independent terms with standard errors
/// se[k] and degrees of freedom dof[k] (infinity where a term's error is exact).
double satterthwaite_dof(std::span<const double> se, std::span<const double> dof) noexcept;

/// Half-width of the 95 % interval of a difference of two independent estimates:
/// t_{0.975, nu} sqrt(se1^2 + se2^2), nu by Welch-Satterthwaite. NaN if either error is not
/// determined (dof <= 0).
double agreement_interval95_w(double se1_w, double dof1, double se2_w, double dof2) noexcept;

/// |p1 - p2| < agreement_interval95_w(se1, dof1, se2, dof2). False if either error is not
/// determined (dof <= 0).
bool in_agreement_t(double p1_w, double se1_w, double dof1, double p2_w, double se2_w,
                    double dof2) noexcept;

/// The memory of a class (ms): the integrated autocorrelation time of its tracers' radius and
/// of their X, whichever is longer, pooled over tracers (the `tracer` column; absent = one).
/// Each tracer's time line is cut into windows of `window_ms` (two mill revolutions: this
/// averages out the circulation's own oscillation, which would otherwise dilute the slow
/// memory of a layer; one revolution underestimates it by up to 2x on tests/power's paths) and the
/// autocorrelation is that of the windows' time-weighted means of r and X; a window less than half
/// covered (gaps longer than max_gap_ms) breaks the series. Geyer's initial positive sequence ends
/// the sum. Never less than one window. std::nullopt when the run is too short to tell (fewer than
/// 8 windows in all, or fewer than 4 pairs of neighbouring windows): blocks cannot then be made
/// long enough, and only tracers can give the error.
std::optional<double> memory_time_ms(const LocationBatch& mill_frame, double window_ms,
                                     double max_gap_ms);

/// Block length (ms) for standard errors: the longer of `requested_ms` and kMemoryBlocks
/// memory times.
double block_length_ms(double requested_ms, double memory_ms) noexcept;

/// Time blocks of every class for standard errors, long enough for the longest memory.
struct ErrorBlocks {
  grid::BlockOptions blocks;        ///< count = B equal blocks over [t_begin, t_end]
  std::optional<double> memory_ms;  ///< the longest class memory; unset if a run is too short
  double requested_block_ms = 0.0;  ///< what the [blocks] options asked for
  std::vector<std::optional<double>> class_memory_ms;  ///< per class
};

/// Plans the blocks: the requested length (`requested.block_ms`, or the span over
/// `requested.count`), raised to kMemoryBlocks times the longest class memory (memory_time_ms
/// with a window of two mill revolutions, `revolution_ms` each); B = floor(span / length), at least
/// 1. A class whose memory cannot be told gives B = 1 (its errors come from tracers or are not
/// determined). `classes` are mill-frame trajectories; the span is [t_begin_ms, t_end_ms].
ErrorBlocks plan_error_blocks(std::span<const LocationBatch* const> classes,
                              const grid::BlockOptions& requested, double t_begin_ms,
                              double t_end_ms, double revolution_ms, double max_gap_ms);

/// Blocks for a memory: B = floor(span / max(span / fine, kMemoryBlocks memory)), within
/// [1, fine]; 1 when the memory could not be told (std::nullopt).
std::size_t memory_block_count(std::size_t fine, double span_ms,
                               std::optional<double> memory_ms) noexcept;

/// Merges a class's consecutive time blocks into `count` blocks (block b is the sum of the
/// fine blocks [b F / count, (b + 1) F / count), F the fine count); the grids are sums, so the
/// merged blocks are what binning with `count` blocks of those bounds gives. count in [1, F].
void merge_blocks(grid::BinnedClass& c, std::size_t count);

/// Physical tracers of a class (column `physical_tracer`, else `tracer`) in G = min(tracers,
/// kJackknifeGroups) groups (tracer rank mod G), each binned on its own over the whole time line
/// (one block). Empty if the class has fewer than 3 tracers or fewer than 3 groups give a usable
/// grid.
std::vector<grid::ClassGrid> tracer_group_grids(const LocationBatch& mill_frame,
                                                const grid::GridOptions& options);

/// Delete-one-group jackknife of every estimator of each class over its tracer groups: the
/// estimator on the class's grid without group j, its regions decided on the charge made from
/// `class_totals` (the whole-time-line grid of each class, power.classes' order) with class k's
/// grid replaced by that one, as the estimate itself decides them on its own data. Where a class
/// has 3 or more groups the jackknife replaces its block errors (source, n - 1 dof), and the
/// totals are recombined (quadrature, Welch-Satterthwaite). `groups[k]` belongs to
/// power.classes[k] (empty: no jackknife). Returns notes for the report (which errors the
/// tracers decided, which are not determined). Throws OptionError if class_totals does not
/// match power.classes.
std::vector<std::string> apply_tracer_jackknife(
    PowerResult& power, const std::vector<std::vector<grid::ClassGrid>>& groups,
    std::span<const grid::ClassGrid* const> class_totals, const PowerOptions& options);

/// Jackknife standard error of leave-one-out values: sqrt((n - 1)/n sum (v_j - mean)^2).
double jackknife_stderr(std::span<const double> leave_one_out) noexcept;

}  // namespace peptflow::power
