// peptflow/grid/eulerian.hpp - time-weighted Eulerian fields of one size class.
//
// Input: one size class's trajectories in the MILL frame (see mill_frame.hpp): a
// LocationBatch with t (ms), x, y, z (mm), optionally the extra column `tracer` (several
// tracers or DEM particles per class; absent = one tracer) and vx, vy, vz (mm/ms = m/s).
// Output: per transverse cell (integrated over the mill length, |Z| <= length/2) the
// class's time fraction f_i, the time-weighted mean position and velocity, the
// time-weighted variances and the number of independent passes.
//
// Time weighting. Within one tracer, sorted by time, a location's weight is half the
// interval to the previous sample plus half the interval to the next; an interval longer
// than GridOptions::max_gap_ms is a gap and contributes nothing (a lost tracer is not
// "present" anywhere), so an isolated sample has weight 0 and is ignored. The camera
// samples faster where it is more sensitive, so counting locations would bias occupancy
// towards the middle of the field of view; weighting by time does not.
//
// Occupancy. With TracerWeighting::equal (the default) each tracer's weights are divided by
// that tracer's total weight in the bin_class call, so f_i of the total grid is the plain
// average over tracers of their time fractions in cell i, and each time block holds its
// share (a block's own f_i weights tracer j by T_jb / T_j, its time in the block over its
// whole time: the same as weighting by time in the block when tracers are seen equally long).
// Physical tracers: the optional column `physical_tracer` names the physical tracer each row
// belongs to (one per recording, or an id that came with the data); the `tracer` ids are then
// fragments of it (the tracker's pieces of one time line). Equal weighting divides by the
// physical tracer's whole time, so fragments count by their observed time and physical tracers
// equally. Without the column every `tracer` id is a physical tracer.
// Grids of separately binned time chunks that are added count each tracer once per chunk. With
// TracerWeighting::by_time the weights stay in seconds, so f_i is the tracers' pooled time in i
// over their pooled time (the average weighted by observation time; identical when all tracers are
// seen equally long, as in DEM). Either way f_i = W_i / W_total where W_total includes what fell
// outside the mill (r > radius or |Z| > length/2): sum_i f_i = 1 - fraction_outside().
//
// Merging: every quantity is stored as a sum (of w, w*value, w*value^2, counts), so grids
// of time chunks, blocks or recordings of the same class add up exactly (ClassGrid::add).
//
// Thread safety: plain values; bin_class is re-entrant (no shared state) and uses
// GridOptions::threads threads of its own, joined before it returns.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/core/options.hpp"
#include "peptflow/grid/mill_frame.hpp"

namespace peptflow::grid {

enum class GridKind {
  polar,      ///< nr rings of equal width x ntheta sectors; theta = atan2(Y, X) from -pi
  cartesian,  ///< nx x ny square-ish cells covering [-R, R]^2; cells beyond r = R hold nothing
};
std::string_view to_string(GridKind k) noexcept;
/// "polar" / "cartesian"; throws OptionError naming `option` otherwise.
GridKind grid_kind_from_string(std::string_view text, const std::string& option = "grid.kind");

enum class TracerWeighting {
  equal,    ///< average over tracers of their time fractions (each tracer counts once per block)
  by_time,  ///< pooled time: tracers count in proportion to how long they were observed
};
std::string_view to_string(TracerWeighting w) noexcept;
TracerWeighting tracer_weighting_from_string(std::string_view text,
                                             const std::string& option = "grid.weighting");

/// Most cells of a grid (nr x ntheta or nx x ny), each bounded to 100,000 alone.
inline constexpr std::size_t kMaxCells = 10'000'000;
/// Most memory the cell sums of one binning may take (bytes): cells x blocks (x threads).
inline constexpr double kMaxGridBytes = 4e9;

/// The message of a grid whose cells x blocks (x copies) need `bytes` > kMaxGridBytes.
std::string grid_memory_message(std::size_t cells, std::size_t blocks, std::size_t copies,
                                double bytes);

/// Layout of the grid and how samples are weighted.
struct GridOptions {
  GridKind kind = GridKind::polar;
  std::size_t nr = 10;  ///< polar: rings of width radius/nr
  std::size_t ntheta =
      36;  ///< polar: sectors of 2 pi/ntheta (a multiple of 4 keeps X = 0 and Y = 0 on cell edges)
  std::size_t nx = 30;        ///< cartesian: columns over [-radius, radius]
  std::size_t ny = 30;        ///< cartesian: rows over [-radius, radius]
  double radius_mm = 0.0;     ///< grid extent = the mill's inner radius (mm), > 0
  double length_mm = 0.0;     ///< samples with |Z| > length/2 count as outside (mm), > 0
  double max_gap_ms = 100.0;  ///< a sampling interval longer than this is a gap (ms), > 0
  TracerWeighting weighting = TracerWeighting::equal;
  /// Threads for bin_class (0: all cores). Results differ between thread counts only by
  /// floating-point summation order.
  std::size_t threads = 1;

  /// Throws OptionError naming the member ("grid.nr", "grid.radius_mm", ...).
  void validate() const;
  /// Options with radius and length taken from the mill (other members default).
  static GridOptions for_mill(const MillGeometry& mill);
};

/// Time blocks for standard errors: the class's time line is split into `count` equal
/// blocks, or blocks of `block_ms` if that is > 0 (the last partial block is dropped when
/// it is shorter than half a block, else kept).
struct BlockOptions {
  std::size_t count = 10;            ///< number of blocks (used if block_ms == 0), >= 1
  double block_ms = 0.0;             ///< block length (ms); e.g. 10 mill revolutions
  std::optional<double> t_begin_ms;  ///< start of the time line; default: first sample
  std::optional<double> t_end_ms;    ///< end of the time line; default: last sample
  /// Throws OptionError naming "blocks.count", "blocks.block_ms" or "blocks.t_end_ms".
  void validate() const;
};

/// The table of GridOptions (core/options.hpp): the keys of an experiment file's [grid]
/// section. radius_mm and length_mm come from [mill] and are not in it; its checks are the
/// per-value ones (validate() checks the whole, with the mill's size).
const options::Table<GridOptions>& grid_option_table();
/// The table of BlockOptions: the keys of [blocks], count and block_s (the block length in
/// seconds, stored as block_ms); t_begin_ms and t_end_ms come from [time].
const options::Table<BlockOptions>& block_option_table();

/// Sums accumulated in one cell. `w` is time in seconds (by_time) or tracer-normalised
/// units (equal); every other member is sum(w * value) or sum(w * value^2).
/// Velocities in m/s (= mm/ms), positions in mm, angular velocity in rad/s.
struct CellSums {
  double w = 0.0;
  double x = 0.0, y = 0.0;              ///< sum w X, sum w Y (mm)
  double vx = 0.0, vy = 0.0, vz = 0.0;  ///< sum w V (m/s)
  double vt = 0.0, vr = 0.0, speed = 0.0, omega = 0.0;
  double vx2 = 0.0, vy2 = 0.0, vt2 = 0.0, vr2 = 0.0, speed2 = 0.0, omega2 = 0.0;
  double ke = 0.0;            ///< sum w |V|^2 / 2 (J/kg)
  std::uint64_t samples = 0;  ///< locations that fell in the cell
  std::uint64_t passes = 0;   ///< entries of a tracer into the cell

  CellSums& operator+=(const CellSums& o) noexcept;
  /// Multiplies every weighted sum by `s` (counts unchanged).
  void scale(double s) noexcept;
};

/// Shape of one cell (mm, mill frame).
struct CellGeometry {
  double x_mm = 0.0, y_mm = 0.0;      ///< centroid of the cell's area
  double area_mm2 = 0.0;              ///< full cell area (cartesian: even beyond r = R)
  double r0_mm = 0.0, r1_mm = 0.0;    ///< polar: ring bounds
  double theta0 = 0.0, theta1 = 0.0;  ///< polar: sector bounds (rad, atan2(Y, X) convention)
  double x0_mm = 0.0, x1_mm = 0.0, y0_mm = 0.0, y1_mm = 0.0;  ///< cartesian bounds
};

/// A face between two neighbouring cells: `normal` points from cell a to cell b.
/// Polar faces are `tangential` (between sectors: the normal is the direction of
/// increasing theta, so the normal velocity is Vt) or `radial` (between rings: Vr);
/// cartesian faces are `x` or `y`.
struct CellFace {
  enum class Kind { tangential, radial, x, y };
  Kind kind = Kind::x;
  std::size_t a = 0, b = 0;
  double nx = 0.0, ny = 0.0;  ///< unit normal (a -> b) at the face centre
  double length_mm = 0.0;
};

/// The means of one cell. Empty cells (w == 0) have occupied == false and all means 0.
struct CellField {
  bool occupied = false;
  double f = 0.0;                       ///< time fraction (occupancy)
  double x_mm = 0.0, y_mm = 0.0;        ///< time-weighted mean position
  double vx = 0.0, vy = 0.0, vz = 0.0;  ///< time-weighted mean velocity (m/s)
  double vt = 0.0;     ///< mean tangential velocity (m/s), + along the shell's motion
  double vr = 0.0;     ///< mean radial velocity (m/s), + outwards
  double speed = 0.0;  ///< mean |V| (3-D, m/s)
  double omega = 0.0;  ///< mean of (X Vy - Y Vx)/r^2 (rad/s), + with the shell
  double var_vx = 0.0, var_vy = 0.0, var_vt = 0.0, var_vr = 0.0, var_speed = 0.0,
         var_omega = 0.0;  ///< time-weighted variances (population)
  std::uint64_t samples = 0, passes = 0;
};

/// The Eulerian grid of one size class (or, from charge_grid(), of the whole charge).
class ClassGrid {
 public:
  ClassGrid() = default;
  /// An empty grid; validates `options`.
  explicit ClassGrid(const GridOptions& options);

  const GridOptions& options() const noexcept { return options_; }
  std::size_t cell_count() const noexcept { return sums_.size(); }
  /// Index of the cell holding mill-frame point (X, Y) (mm), or std::nullopt beyond r = R.
  std::optional<std::size_t> cell_index(double x_mm, double y_mm) const noexcept;
  /// Polar: index of ring ir, sector it. Cartesian: column ir (x), row it (y).
  std::size_t index(std::size_t ir, std::size_t it) const noexcept;
  CellGeometry geometry(std::size_t cell) const;
  /// Faces between neighbouring cells (polar: sectors wrap around; none across r = 0).
  std::vector<CellFace> faces() const;

  /// Adds another grid of the same layout (throws Error if the layouts differ).
  void add(const ClassGrid& other);

  const std::vector<CellSums>& sums() const noexcept { return sums_; }
  std::vector<CellSums>& sums() noexcept { return sums_; }
  /// W_total: all weight, inside and outside the mill.
  double total_weight() const noexcept { return total_weight_; }
  /// Weight of samples beyond r = R or |Z| = length/2.
  double outside_weight() const noexcept { return outside_weight_; }
  /// Observed time (s) behind the grid (sum of the raw time weights, inside and outside).
  double observed_time_s() const noexcept { return observed_s_; }
  bool has_velocity() const noexcept { return has_velocity_; }
  /// outside_weight / total_weight (0 for an empty grid).
  double fraction_outside() const noexcept;
  /// f_i = W_i / W_total (0 for an empty grid).
  double occupancy(std::size_t cell) const noexcept;
  /// The means of cell `cell`.
  CellField field(std::size_t cell) const;

  /// Multiplies every weighted sum, W_total and the outside weight by `s` (not the
  /// observed time nor the counts): used to weight classes by mass.
  void scale(double s) noexcept;

  /// Low-level accumulation used by bin_class and charge_grid.
  void add_totals(double total_weight, double outside_weight, double observed_s, bool velocity);

 private:
  GridOptions options_{};
  std::vector<CellSums> sums_;
  double total_weight_ = 0.0, outside_weight_ = 0.0, observed_s_ = 0.0;
  bool has_velocity_ = true;
  bool any_input_ = false;
};

/// A class binned as a whole and per time block.
struct BinnedClass {
  ClassGrid total;                ///< the sum of the blocks
  std::vector<ClassGrid> blocks;  ///< one grid per time block, in time order
  double t_begin_ms = 0.0, t_end_ms = 0.0, block_ms = 0.0;
  std::size_t tracers = 0;            ///< distinct tracer ids (tracks or fragments)
  std::size_t physical_tracers = 0;   ///< distinct physical tracers with observed time
  std::uint64_t samples_used = 0;     ///< locations with weight > 0 inside the time line
  std::uint64_t samples_ignored = 0;  ///< isolated (weight 0) or outside the time line
};

/// Bins one class's mill-frame trajectories. Rows need not be sorted (they are ordered by
/// tracer, then time). Throws Error if the batch is empty of usable samples, has
/// non-finite t/x/y/z or velocities, or only some of vx, vy, vz; without vx, vy, vz the
/// grid has has_velocity() == false (enough for the lever-arm power).
BinnedClass bin_class(const LocationBatch& mill_frame_locations, const GridOptions& options,
                      const BlockOptions& blocks = {});

/// The whole charge: each class's sums scaled by M_k / W_k,total and added, so that the
/// result's occupancy(i) is the mass fraction in cell i and its means are mass-weighted
/// over classes. `masses_kg` must be > 0 and match `grids` in size and layout.
ClassGrid charge_grid(std::span<const ClassGrid* const> grids, std::span<const double> masses_kg);

}  // namespace peptflow::grid
