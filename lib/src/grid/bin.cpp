// bin_class: time-weighted binning of one class's trajectories (grid/eulerian.hpp), in
// stages: the columns checked, the rows ordered by tracer and time, the time line and its
// blocks, pass 1 (each tracer's time, the block totals), pass 2 (the cell sums, in
// parallel over row ranges), the merge.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <thread>

#include "peptflow/core/error.hpp"
#include "peptflow/core/parallel.hpp"
#include "peptflow/grid/eulerian.hpp"

namespace peptflow::grid {
namespace {

const std::vector<double>* column(const LocationBatch& b, std::string_view name) {
  const ExtraColumn* c = b.find_extra(name);
  return c ? &c->values : nullptr;
}

/// The columns binning reads; every row checked finite.
struct Columns {
  const std::vector<double>* tracer = nullptr;
  const std::vector<double>* physical = nullptr;
  const std::vector<double>*vx = nullptr, *vy = nullptr, *vz = nullptr;
  bool velocity = false;
};

Columns checked_columns(const LocationBatch& locs) {
  Columns c;
  c.tracer = column(locs, "tracer");
  c.physical = column(locs, "physical_tracer");
  c.vx = column(locs, "vx");
  c.vy = column(locs, "vy");
  c.vz = column(locs, "vz");
  const int nv = (c.vx ? 1 : 0) + (c.vy ? 1 : 0) + (c.vz ? 1 : 0);
  if (nv != 0 && nv != 3) throw Error("Eulerian grid: the locations have only some of vx, vy, vz");
  c.velocity = nv == 3;
  for (std::size_t i = 0; i < locs.size(); ++i) {
    for (std::size_t k = 0; k < 4; ++k)
      if (!std::isfinite(locs(i, k)))
        throw Error(fmt::format("Eulerian grid: row {} has a non-finite {}", i,
                                LocationBatch::column_names[k]));
    if (c.tracer && !std::isfinite((*c.tracer)[i]))
      throw Error(fmt::format("Eulerian grid: row {} has a non-finite tracer id", i));
    if (c.physical && !std::isfinite((*c.physical)[i]))
      throw Error(fmt::format("Eulerian grid: row {} has a non-finite physical_tracer id", i));
    if (c.velocity &&
        !(std::isfinite((*c.vx)[i]) && std::isfinite((*c.vy)[i]) && std::isfinite((*c.vz)[i])))
      throw Error(fmt::format("Eulerian grid: row {} has a non-finite velocity", i));
  }
  return c;
}

/// The time line [t0, t_end] (ms) in nb blocks of bl ms.
struct TimeLine {
  double t0 = 0.0, t1 = 0.0, t_end = 0.0, bl = 0.0;
  std::size_t nb = 0;
  std::size_t block_of(double t) const {
    return std::min(static_cast<std::size_t>((t - t0) / bl), nb - 1);
  }
};

/// Cells, blocks and threads are each bounded, but not their product: one CellSums per
/// cell per block (and per block again in each extra thread's copy) must fit.
void check_memory(const GridOptions& options, const BlockOptions& blocks, std::size_t nb,
                  std::size_t n) {
  const std::size_t cells =
      options.kind == GridKind::polar ? options.nr * options.ntheta : options.nx * options.ny;
  std::size_t th = resolve_threads(options.threads);
  th = std::min(th, std::max<std::size_t>(1, n / 65536));
  const double bytes = static_cast<double>(cells) *
                       (static_cast<double>(nb) * static_cast<double>(th) + 1.0) *
                       static_cast<double>(sizeof(CellSums));
  if (bytes > kMaxGridBytes)
    throw OptionError(blocks.block_ms > 0.0 ? "blocks.block_ms" : "blocks.count",
                      grid_memory_message(cells, nb, th, bytes));
}

TimeLine time_line(const LocationBatch& locs, const GridOptions& options,
                   const BlockOptions& blocks) {
  const std::size_t n = locs.size();
  TimeLine tl;
  double t0 = std::numeric_limits<double>::infinity(), t1 = -t0;
  for (std::size_t i = 0; i < n; ++i) {
    t0 = std::min(t0, locs(i, LocationBatch::t));
    t1 = std::max(t1, locs(i, LocationBatch::t));
  }
  if (blocks.t_begin_ms) t0 = *blocks.t_begin_ms;
  if (blocks.t_end_ms) t1 = *blocks.t_end_ms;
  if (n == 0 || !(t1 > t0))
    throw Error("Eulerian grid: no time line (fewer than two distinct sample times)");
  std::size_t nb;
  double bl;
  if (blocks.block_ms > 0.0) {
    const double q = (t1 - t0) / blocks.block_ms;
    nb = static_cast<std::size_t>(std::floor(q));
    if (q - static_cast<double>(nb) >= 0.5 || nb == 0) ++nb;  // keep a partial block of >= half
    bl = blocks.block_ms;
  } else {
    nb = blocks.count;
    bl = (t1 - t0) / static_cast<double>(nb);
  }
  if (nb > 100000)
    throw OptionError(blocks.block_ms > 0.0 ? "blocks.block_ms" : "blocks.count",
                      fmt::format("gives {} time blocks; at most 100000 are supported", nb));
  check_memory(options, blocks, nb, n);
  tl.t0 = t0;
  tl.t1 = t1;
  tl.nb = nb;
  tl.bl = bl;
  tl.t_end = std::min(t1, t0 + bl * static_cast<double>(nb));
  return tl;
}

/// Rows order[first, last) of one tracer and its weight per ms (0: no usable time).
struct Run {
  std::size_t first, last;
  double unit;
};

/// The passes over the ordered rows of one class.
class Binner {
 public:
  Binner(const LocationBatch& locs, const GridOptions& options, const Columns& cols,
         const TimeLine& tl, BinnedClass& out)
      : locs_(locs), options_(options), cols_(cols), tl_(tl), out_(out), order_(locs.size()) {
    order_rows();
  }

  /// Pass 1 (serial, cheap): each tracer's time per block, for equal weighting and the
  /// block totals. Equal weighting normalises by the PHYSICAL tracer's whole time: the
  /// fragments of one tracer (tracker ids sharing one `physical_tracer`) are pieces of one
  /// time line, weighted by their observed time, never averaged as if they were tracers.
  void tracer_runs();

  /// Pass 2 in parallel over row ranges, then the parts summed in part order into the
  /// blocks, with their totals.
  void accumulate_all();

 private:
  struct State {
    bool valid = false, inside = false, after_gap = false;
    double w = 0.0;
    std::size_t block = 0, cell = 0;
  };

  double tr(std::size_t i) const { return cols_.tracer ? (*cols_.tracer)[i] : 0.0; }
  double t(std::size_t k) const { return locs_(order_[k], LocationBatch::t); }
  /// Order by (tracer, time); stable so equal times keep file order.
  void order_rows();
  /// Time weight (ms) of the k-th sample of the tracer occupying order[first, last), and
  /// whether the interval before it is a gap. Intervals longer than max_gap count nothing.
  double weight(std::size_t k, std::size_t first, std::size_t last, bool& after_gap) const {
    const double gap = options_.max_gap_ms;
    const double tk = t(k);
    const double dp = k > first ? tk - t(k - 1) : gap + 1.0;
    const double dn = k + 1 < last ? t(k + 1) - tk : gap + 1.0;
    after_gap = !(dp <= gap);
    return 0.5 * (dp <= gap ? dp : 0.0) + 0.5 * (dn <= gap ? dn : 0.0);
  }
  State classify(std::size_t k, const Run& run) const;
  /// Accumulates order[a, b) into per-block sums (`sums[block]` points at ncells CellSums)
  /// and outside weights.
  void accumulate(std::size_t a, std::size_t b, const std::vector<CellSums*>& sums,
                  std::vector<double>& outside) const;
  void add_sample(CellSums& c, std::size_t row, double w, bool enters) const;

  const LocationBatch& locs_;
  const GridOptions& options_;
  const Columns& cols_;
  const TimeLine& tl_;
  BinnedClass& out_;
  std::vector<std::size_t> order_;
  std::vector<Run> runs_;
  std::vector<double> block_total_, block_observed_;
};

void Binner::order_rows() {
  const std::size_t n = order_.size();
  std::iota(order_.begin(), order_.end(), std::size_t{0});
  auto before = [&](std::size_t a, std::size_t b) {
    const double ta = tr(a), tb = tr(b);
    if (ta != tb) return ta < tb;
    return locs_(a, LocationBatch::t) < locs_(b, LocationBatch::t);
  };
  // Trajectory files are usually already ordered by tracer and time: skip the sort then.
  bool sorted = true;
  for (std::size_t i = 1; i < n && sorted; ++i) sorted = !before(i, i - 1);
  if (!sorted) std::stable_sort(order_.begin(), order_.end(), before);
}

void Binner::tracer_runs() {
  const std::size_t n = order_.size();
  const std::vector<double>* physical = cols_.physical;
  std::vector<double> run_ms, run_physical;
  std::map<double, double> physical_ms;  // physical id -> its observed time (ms)
  for (std::size_t first = 0; first < n;) {
    std::size_t last = first;
    while (last < n && tr(order_[last]) == tr(order_[first])) ++last;
    ++out_.tracers;
    const double pid = physical ? (*physical)[order_[first]] : tr(order_[first]);
    double tracer_ms = 0.0;
    for (std::size_t k = first; k < last; ++k) {
      if (physical && (*physical)[order_[k]] != pid)
        throw Error(
            fmt::format("Eulerian grid: rows of tracer {} belong to physical tracers {} and "
                        "{}; a fragment is a piece of one tracer",
                        tr(order_[first]), pid, (*physical)[order_[k]]));
      bool after_gap;
      const double w = weight(k, first, last, after_gap);
      const double tk = t(k);
      if (!(w > 0.0) || tk < tl_.t0 || tk > tl_.t_end) {
        ++out_.samples_ignored;
        continue;
      }
      ++out_.samples_used;
      tracer_ms += w;
    }
    physical_ms[pid] += tracer_ms;
    runs_.push_back({first, last, 0.0});
    run_ms.push_back(tracer_ms);
    run_physical.push_back(pid);
    first = last;
  }
  for (const auto& [pid, ms] : physical_ms)
    if (ms > 0.0) ++out_.physical_tracers;
  block_total_.assign(tl_.nb, 0.0);
  block_observed_.assign(tl_.nb, 0.0);
  for (std::size_t r = 0; r < runs_.size(); ++r) {
    // Equal tracer weighting: divide by the physical tracer's whole time in this call, so
    // the total grid is the plain average over physical tracers of their time fractions
    // and each block holds its share of it.
    if (!(run_ms[r] > 0.0)) continue;
    const double pms = physical_ms[run_physical[r]];
    const double unit = options_.weighting == TracerWeighting::equal ? 1.0 / pms : 1e-3;
    runs_[r].unit = unit;
    for (std::size_t k = runs_[r].first; k < runs_[r].last; ++k) {
      bool after_gap;
      const double w = weight(k, runs_[r].first, runs_[r].last, after_gap);
      const double tk = t(k);
      if (!(w > 0.0) || tk < tl_.t0 || tk > tl_.t_end) continue;
      block_total_[tl_.block_of(tk)] += w * unit;
      block_observed_[tl_.block_of(tk)] += w * 1e-3;
    }
  }
}

Binner::State Binner::classify(std::size_t k, const Run& run) const {
  State st;
  const double wms = weight(k, run.first, run.last, st.after_gap);
  const double tk = t(k);
  if (!(wms > 0.0) || tk < tl_.t0 || tk > tl_.t_end || run.unit == 0.0) return st;
  st.valid = true;
  st.w = wms * run.unit;
  st.block = tl_.block_of(tk);
  const std::size_t row = order_[k];
  if (std::abs(locs_(row, LocationBatch::z)) <= 0.5 * options_.length_mm) {
    const auto c =
        out_.total.cell_index(locs_(row, LocationBatch::x), locs_(row, LocationBatch::y));
    if (c) {
      st.inside = true;
      st.cell = *c;
    }
  }
  return st;
}

void Binner::add_sample(CellSums& c, std::size_t row, double w, bool enters) const {
  const double X = locs_(row, LocationBatch::x), Y = locs_(row, LocationBatch::y);
  c.w += w;
  c.x += w * X;
  c.y += w * Y;
  ++c.samples;
  if (enters) ++c.passes;
  if (!cols_.velocity) return;
  const double r2_min = 1e-18 * options_.radius_mm * options_.radius_mm;  // on the axis
  const double vx = (*cols_.vx)[row], vy = (*cols_.vy)[row], vz = (*cols_.vz)[row];
  const double r2 = X * X + Y * Y;
  double vt = 0.0, vr = 0.0, om = 0.0;
  if (r2 > r2_min) {
    const double inv_r = 1.0 / std::sqrt(r2);
    const double cross = X * vy - Y * vx;
    vt = cross * inv_r;
    vr = (X * vx + Y * vy) * inv_r;
    om = cross * inv_r * inv_r * 1e3;  // (mm/ms)/mm = 1/ms -> rad/s
  }
  const double v2 = vx * vx + vy * vy + vz * vz;
  const double sp = std::sqrt(v2);
  c.vx += w * vx;
  c.vy += w * vy;
  c.vz += w * vz;
  c.vt += w * vt;
  c.vr += w * vr;
  c.speed += w * sp;
  c.omega += w * om;
  c.vx2 += w * vx * vx;
  c.vy2 += w * vy * vy;
  c.vt2 += w * vt * vt;
  c.vr2 += w * vr * vr;
  c.speed2 += w * v2;
  c.omega2 += w * om * om;
  c.ke += w * 0.5 * v2;
}

void Binner::accumulate(std::size_t a, std::size_t b, const std::vector<CellSums*>& sums,
                        std::vector<double>& outside) const {
  // The run holding a.
  std::size_t r = static_cast<std::size_t>(
      std::upper_bound(runs_.begin(), runs_.end(), a,
                       [](std::size_t k, const Run& run) { return k < run.first; }) -
      runs_.begin() - 1);
  State prev;
  if (a > runs_[r].first) prev = classify(a - 1, runs_[r]);
  for (std::size_t k = a; k < b; ++k) {
    while (k >= runs_[r].last) {
      ++r;
      prev = State{};
    }
    const State st = classify(k, runs_[r]);
    const State before_k = prev;
    prev = st;
    if (!st.valid) continue;
    if (!st.inside) {
      outside[st.block] += st.w;
      continue;
    }
    const bool enters =
        st.after_gap || !before_k.valid || !before_k.inside || before_k.cell != st.cell;
    add_sample(sums[st.block][st.cell], order_[k], st.w, enters);
  }
}

void Binner::accumulate_all() {
  const std::size_t n = order_.size(), nb = tl_.nb, ncells = out_.total.cell_count();
  std::size_t threads = resolve_threads(options_.threads);
  threads = std::min(threads, std::max<std::size_t>(1, n / 65536));  // small inputs: one thread
  // Part j of the rows accumulates into dst[j] (part 0 straight into the result); the parts
  // are then summed in part order.
  std::vector<std::vector<CellSums>> local(threads - 1, std::vector<CellSums>(nb * ncells));
  std::vector<std::vector<CellSums*>> dst(threads, std::vector<CellSums*>(nb));
  for (std::size_t k = 0; k < nb; ++k) {
    dst[0][k] = out_.blocks[k].sums().data();
    for (std::size_t j = 1; j < threads; ++j) dst[j][k] = local[j - 1].data() + k * ncells;
  }
  std::vector<std::vector<double>> local_out(threads, std::vector<double>(nb, 0.0));
  if (n > 0)
    parallel_for(threads, threads, [&](std::size_t j, std::size_t) {
      accumulate(n * j / threads, n * (j + 1) / threads, dst[j], local_out[j]);
    });
  for (std::size_t k = 0; k < nb; ++k) {
    double outside = 0.0;
    for (std::size_t j = 0; j < threads; ++j) {
      if (j > 0)
        for (std::size_t i = 0; i < ncells; ++i) dst[0][k][i] += dst[j][k][i];
      outside += local_out[j][k];
    }
    if (block_total_[k] > 0.0)
      out_.blocks[k].add_totals(block_total_[k], outside, block_observed_[k], cols_.velocity);
  }
}

}  // namespace

BinnedClass bin_class(const LocationBatch& locs, const GridOptions& options,
                      const BlockOptions& blocks) {
  options.validate();
  blocks.validate();
  const Columns cols = checked_columns(locs);
  const TimeLine tl = time_line(locs, options, blocks);

  BinnedClass out;
  out.t_begin_ms = tl.t0;
  out.t_end_ms = tl.t_end;
  out.block_ms = tl.bl;
  out.blocks.assign(tl.nb, ClassGrid(options));
  out.total = ClassGrid(options);

  Binner binner(locs, options, cols, tl, out);
  binner.tracer_runs();
  binner.accumulate_all();
  if (out.samples_used == 0)
    throw Error(
        "Eulerian grid: no usable samples (every sample is isolated by gaps longer than "
        "grid.max_gap_ms or outside the time line)");
  for (const ClassGrid& g : out.blocks) out.total.add(g);
  // Every sample outside the mill: the mill's centre or axis is not in the data's frame
  // (or its units); the fields would be empty and every power 0 W without a word.
  if (out.total.total_weight() > 0.0 && !(out.total.fraction_outside() < 1.0))
    throw Error(fmt::format(
        "Eulerian grid: every sample lies outside the mill (radius {} mm, length {} mm about "
        "its axis): are the mill's centre and axis in the frame and units of the data?",
        options.radius_mm, options.length_mm));
  return out;
}

}  // namespace peptflow::grid
