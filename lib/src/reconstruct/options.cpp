// ReconstructOptions: its table (every option of every method) and its validation.
#include "peptflow/reconstruct/options.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/core/parallel.hpp"

namespace peptflow::reconstruct {
namespace {

using O = ReconstructOptions;
namespace op = options;

/// `fov` as text: "sample" (each sample's LoR bounding box) or six numbers
/// xmin,ymin,zmin,xmax,ymax,zmax (mm).
std::string fov_text(const O& o) {
  const MultiOptions& m = o.multi;
  if (!m.fov_set) return "sample";
  return fmt::format("{},{},{},{},{},{}", op::format_real(m.fov_min[0]),
                     op::format_real(m.fov_min[1]), op::format_real(m.fov_min[2]),
                     op::format_real(m.fov_max[0]), op::format_real(m.fov_max[1]),
                     op::format_real(m.fov_max[2]));
}

void set_fov(O& o, std::string_view text, const std::string& option) {
  if (text == "sample") {
    o.multi.fov_set = false;
    return;
  }
  const std::vector<double> v = op::parse_real_list(text, option);
  if (v.size() != 6)
    throw OptionError(
        option, fmt::format("expected 'sample' or xmin,ymin,zmin,xmax,ymax,zmax, got '{}'", text));
  for (std::size_t c = 0; c < 3; ++c) {
    o.multi.fov_min[c] = v[c];
    o.multi.fov_max[c] = v[c + 3];
  }
  o.multi.fov_set = true;
}

/// Marks an entry as one that does not change the results (left out of the provenance).
op::Entry<O> execution_only(op::Entry<O> e) {
  e.execution_only = true;
  return e;
}

std::vector<op::Entry<O>> sampling_entries() {
  return {
      op::choice<O>(
          "method",
          "birmingham (classic, as pept), robust (for heavily corrupted data) or multi "
          "(several tracers: cutpoints clustered by density)",
          {"birmingham", "robust", "multi"}, [](auto& o) -> auto& { return o.method; },
          [](ReconstructMethod m) { return to_string(m); },
          [](std::string_view v, const std::string& n) {
            return reconstruct_method_from_string(v, n);
          }),
      op::count<O>(
          "sample_size", "LoRs", "LoRs per sample", [](auto& o) -> auto& { return o.sample_size; },
          op::at_least(2)),
      op::count<O>(
          "overlap", "LoRs", "LoRs shared by consecutive samples (< sample size)",
          [](auto& o) -> auto& { return o.overlap; }),
      op::with_flag(op::real<O>(
                        "time_window_ms", "ms",
                        "> 0: samples are time windows of this length instead of LoR "
                        "counts",
                        [](auto& o) -> auto& { return o.time_window_ms; }, op::at_least(0)),
                    "time-window"),
      op::with_flag(op::real<O>(
                        "time_overlap_ms", "ms", "overlap of consecutive time windows",
                        [](auto& o) -> auto& { return o.time_overlap_ms; }, op::at_least(0)),
                    "time-overlap"),
      execution_only(op::count<O>(
          "threads", "", "worker threads (0: all cores)",
          [](auto& o) -> auto& { return o.threads; }, op::between(0, 4096))),
      execution_only(op::real<O>(
          "max_work_hours", "h",
          "refuse a run estimated (from the input's size) to take longer; 0: no limit",
          [](auto& o) -> auto& { return o.max_work_hours; }, op::at_least(0))),
      execution_only(
          op::with_flag(op::count<O>(
                            "chunk_rows", "LoRs", "LoRs read per chunk",
                            [](auto& o) -> auto& { return o.chunk_rows; }, op::at_least(1)),
                        "chunk")),
  };
}

std::vector<op::Entry<O>> birmingham_entries() {
  return {
      op::real<O>(
          "fopt", "",
          "birmingham, robust: fraction of each sample's LoRs kept for the "
          "final fit",
          [](auto& o) -> auto& { return o.birmingham.fopt; }, op::between(0, 1, true)),
      op::real<O>(
          "drop_factor", "",
          "birmingham, robust: lines further than this times the RMS distance are "
          "dropped each iteration",
          [](auto& o) -> auto& { return o.birmingham.drop_factor; }, op::positive()),
      op::count<O>(
          "min_used", "LoRs", "birmingham, robust: fewest lines in the final fit",
          [](auto& o) -> auto& { return o.birmingham.min_used; }, op::at_least(2)),
      op::real<O>(
          "min_eigen_ratio", "",
          "birmingham, robust: smallest / largest eigenvalue of the normal matrix below "
          "which a sample is near-parallel",
          [](auto& o) -> auto& { return o.birmingham.min_eigen_ratio; },
          op::between(0, 1, true, true)),
      op::real<O>(
          "tukey_c", "", "robust: Tukey biweight constant, in units of the blur scale",
          [](auto& o) -> auto& { return o.birmingham.tukey_c; }, op::positive()),
      op::real<O>(
          "tukey_c_efficient", "",
          "robust: the efficient Tukey constant; per sample the one of tukey_c and this "
          "with the smaller estimated variance is used (0: tukey_c only)",
          [](auto& o) -> auto& { return o.birmingham.tukey_c_efficient; }, op::at_least(0)),
      op::with_flag(
          op::real<O>(
              "robust_sigma_mm", "mm", "robust: per-axis blur scale (0: estimate per sample)",
              [](auto& o) -> auto& { return o.birmingham.robust_sigma_mm; }, op::at_least(0)),
          "robust-sigma"),
      op::count<O>(
          "robust_iterations", "", "robust: most IRLS iterations per scale estimate",
          [](auto& o) -> auto& { return o.birmingham.robust_iterations; }, op::at_least(1)),
      op::real<O>(
          "robust_tolerance_mm", "mm", "robust: IRLS stops when the point moves less",
          [](auto& o) -> auto& { return o.birmingham.robust_tolerance_mm; }, op::positive()),
      op::real<O>(
          "tof_fwhm_ps", "ps",
          "birmingham, robust: time of flight, the coincidence timing resolution (FWHM) of "
          "LoRs with a tof_dt column (pept's t1 ... t2); 0: ignore time of flight",
          [](auto& o) -> auto& { return o.birmingham.tof_fwhm_ps; }, op::between(0, 1e6)),
      op::boolean<O>(
          "prefetch", "read the next chunk while this one is reconstructed",
          [](auto& o) -> auto& { return o.birmingham.prefetch; }),
  };
}

std::vector<op::Entry<O>> multi_entries() {
  return {
      op::count<O>(
          "tracers", "",
          "multi: at most this many locations per sample, the densest "
          "(0: as found)",
          [](auto& o) -> auto& { return o.multi.tracers; }, op::between(0, 1000)),
      op::count<O>(
          "max_sample_lors", "LoRs", "multi: most lines a time window uses",
          [](auto& o) -> auto& { return o.multi.max_sample_lors; }, op::between(2, 4096)),
      op::count<O>(
          "max_partners", "", "multi: partners per line (0: all pairs)",
          [](auto& o) -> auto& { return o.multi.max_partners; }),
      op::with_flag(op::real<O>(
                        "max_distance_mm", "mm",
                        "multi: largest distance between two LoRs whose cutpoint is kept",
                        [](auto& o) -> auto& { return o.multi.max_distance_mm; }, op::positive()),
                    "max-distance"),
      op::real<O>(
          "min_angle_deg", "deg", "multi: smallest angle between two LoRs of a cutpoint",
          [](auto& o) -> auto& { return o.multi.min_angle_deg; }, op::between(0, 90, false, true)),
      op::text<O>("fov", "mm",
                  "multi: cutpoint field of view, 'sample' (each sample's LoR bounding box) or "
                  "xmin,ymin,zmin,xmax,ymax,zmax",
                  fov_text, set_fov),
      op::with_flag(op::real<O>(
                        "cell_mm", "mm", "multi: clustering cell size",
                        [](auto& o) -> auto& { return o.multi.cell_mm; }, op::positive()),
                    "cell"),
      op::count<O>(
          "min_cell_points", "", "multi: fewest cutpoints of a dense cell",
          [](auto& o) -> auto& { return o.multi.min_cell_points; }, op::at_least(1)),
      op::real<O>(
          "cell_fraction", "", "multi: dense cell threshold, fraction of the fullest cell",
          [](auto& o) -> auto& { return o.multi.cell_fraction; }, op::between(0, 1)),
      op::real_list<O>(
          "split_levels", "", "multi: density levels at which a cluster is split, increasing",
          [](auto& o) -> auto& { return o.multi.split_levels; }, op::between(0, 1, true)),
      op::count<O>(
          "min_cluster_cutpoints", "", "multi: fewest cutpoints of a cluster",
          [](auto& o) -> auto& { return o.multi.min_cluster_cutpoints; }),
      op::real<O>(
          "cluster_fraction", "", "multi: fewest cutpoints of a cluster, fraction of the largest",
          [](auto& o) -> auto& { return o.multi.cluster_fraction; }, op::between(0, 1)),
      op::choice<O>(
          "refine", "multi: lors (fit of the voting lines) or cutpoints (their clipped mean)",
          {"lors", "cutpoints"}, [](auto& o) -> auto& { return o.multi.refine; },
          [](Refine r) { return to_string(r); },
          [](std::string_view v, const std::string& n) { return refine_from_string(v, n); }),
      op::real<O>(
          "vote_fraction", "", "multi: a line votes with this fraction of the most votes",
          [](auto& o) -> auto& { return o.multi.vote_fraction; }, op::between(0, 1)),
      op::real<O>(
          "clip_factor", "", "multi: sigma-clipping factor",
          [](auto& o) -> auto& { return o.multi.clip_factor; }, op::positive()),
      op::count<O>(
          "clip_iterations", "", "multi: most sigma-clipping rounds",
          [](auto& o) -> auto& { return o.multi.clip_iterations; }),
      op::count<O>(
          "multi_min_used", "", "multi: fewest lines (or cutpoints) in a location",
          [](auto& o) -> auto& { return o.multi.min_used; }, op::at_least(2)),
      op::real<O>(
          "used_fraction", "", "multi: fewest lines of a location, fraction of the strongest",
          [](auto& o) -> auto& { return o.multi.used_fraction; }, op::between(0, 1)),
      op::real<O>(
          "merge_distance_mm", "mm", "multi: closer clusters are one tracer",
          [](auto& o) -> auto& { return o.multi.merge_distance_mm; }, op::at_least(0)),
      op::real<O>(
          "merge_shared_fraction", "",
          "multi: a cluster sharing more of its lines with a kept one is merged (1: off)",
          [](auto& o) -> auto& { return o.multi.merge_shared_fraction; }, op::between(0, 1)),
  };
}

/// min_lor_length_mm is one option of both methods.
op::Entry<O> min_lor_length_entry() {
  auto e = op::real<O>(
      "min_lor_length_mm", "mm", "shorter LoRs have no direction: left out",
      [](auto& o) -> auto& { return o.birmingham.min_lor_length_mm; }, op::at_least(0));
  auto set_one = e.set;
  e.set = [set_one](O& o, std::string_view v) {
    set_one(o, v);
    o.multi.min_lor_length_mm = o.birmingham.min_lor_length_mm;
  };
  return e;
}

op::Table<O> make_table() {
  std::vector<op::Entry<O>> all = sampling_entries();
  for (auto& e : birmingham_entries()) all.push_back(std::move(e));
  all.push_back(min_lor_length_entry());
  for (auto& e : multi_entries()) all.push_back(std::move(e));
  return op::Table<O>(std::move(all));
}

// Which methods use an option (bits; the groups of make_table).
constexpr unsigned kBirmingham = 1, kRobust = 2, kMulti = 4, kAll = 7;

unsigned method_bit(ReconstructMethod m) {
  switch (m) {
    case ReconstructMethod::birmingham:
      return kBirmingham;
    case ReconstructMethod::robust:
      return kRobust;
    case ReconstructMethod::multi:
      return kMulti;
  }
  return kAll;
}

unsigned users_of(const std::string& name) {
  static const std::map<std::string, unsigned> users = [] {
    std::map<std::string, unsigned> u;
    for (const auto& e : sampling_entries()) u[e.name] = kAll;
    for (const auto& e : birmingham_entries()) u[e.name] = kBirmingham | kRobust;
    for (const char* n : {"tukey_c", "tukey_c_efficient", "robust_sigma_mm", "robust_iterations",
                          "robust_tolerance_mm"})
      u[n] = kRobust;
    u["min_lor_length_mm"] = kAll;
    for (const auto& e : multi_entries()) u[e.name] = kMulti;
    return u;
  }();
  const auto it = users.find(name);
  return it == users.end() ? kAll : it->second;
}

std::string method_names(unsigned bits) {
  std::string s;
  for (auto m :
       {ReconstructMethod::birmingham, ReconstructMethod::robust, ReconstructMethod::multi})
    if (bits & method_bit(m)) s += (s.empty() ? "" : " and ") + std::string(to_string(m));
  return s;
}

}  // namespace

double estimated_hours(const ReconstructOptions& o, double lors) {
  const double per_lor =
      o.time_window_ms > 0
          ? o.time_window_ms / std::max(o.time_window_ms - o.time_overlap_ms, 1e-300)
          : static_cast<double>(o.sample_size) /
                static_cast<double>(std::max<std::size_t>(o.sample_size - o.overlap, 1));
  const double rate = o.method == ReconstructMethod::multi    ? 2e6
                      : o.method == ReconstructMethod::robust ? 5e6
                                                              : 1e7;
  const double threads = static_cast<double>(resolve_threads(o.threads));
  return lors * per_lor / (rate * threads) / 3600.0;
}

void check_work(const ReconstructOptions& o, double lors, std::string_view what) {
  if (!(o.max_work_hours > 0)) return;
  const double hours = estimated_hours(o, lors);
  if (hours <= o.max_work_hours) return;
  throw OptionError("max_work_hours",
                    fmt::format("about {:.3g} LoRs ({}) with these options is about {:.3g} hours "
                                "of work, more than the {:g} h allowed: use a smaller overlap or "
                                "a part of the recording, or set max_work_hours to 0 (no limit) "
                                "to run it anyway",
                                lors, what, hours, o.max_work_hours));
}

std::vector<IgnoredOption> ignored_options(const ReconstructOptions& o) {
  const ReconstructOptions defaults;
  std::vector<IgnoredOption> out;
  for (const auto& e : reconstruct_option_table().entries()) {
    if (e.get(o) == e.get(defaults)) continue;
    const unsigned users = users_of(e.name);
    if (!(users & method_bit(o.method))) {
      out.push_back({e.name, fmt::format("is used by method {} only: method {} ignores it",
                                         method_names(users), to_string(o.method))});
    } else if (o.time_window_ms > 0 && (e.name == "sample_size" || e.name == "overlap")) {
      out.push_back({e.name,
                     "counts LoRs per sample, but the samples are time windows (a time "
                     "window is set): it is ignored"});
    } else if (o.time_window_ms == 0 && e.name == "time_overlap_ms") {
      out.push_back({e.name,
                     "overlaps time windows, but no time window is set (the samples are "
                     "LoR counts): it is ignored"});
    }
  }
  return out;
}

std::string_view to_string(ReconstructMethod m) noexcept {
  switch (m) {
    case ReconstructMethod::birmingham:
      return "birmingham";
    case ReconstructMethod::robust:
      return "robust";
    case ReconstructMethod::multi:
      return "multi";
  }
  return "?";
}

ReconstructMethod reconstruct_method_from_string(std::string_view name, std::string_view option) {
  if (name == "birmingham" || name == "classic") return ReconstructMethod::birmingham;
  if (name == "robust") return ReconstructMethod::robust;
  if (name == "multi") return ReconstructMethod::multi;
  throw OptionError(
      std::string(option),
      fmt::format("unknown method '{}' (expected birmingham, robust or multi)", name));
}

const options::Table<ReconstructOptions>& reconstruct_option_table() {
  static const options::Table<ReconstructOptions> table = make_table();
  return table;
}

BirminghamOptions ReconstructOptions::birmingham_options() const {
  BirminghamOptions b = birmingham;
  b.method = method == ReconstructMethod::robust ? Method::robust : Method::birmingham;
  b.sample_size = sample_size;
  b.overlap = overlap;
  b.time_window_ms = time_window_ms;
  b.time_overlap_ms = time_overlap_ms;
  b.threads = threads;
  b.chunk_rows = chunk_rows;
  b.cancel = cancel;
  return b;
}

MultiOptions ReconstructOptions::multi_options() const {
  MultiOptions m = multi;
  m.sample_size = sample_size;
  m.overlap = overlap;
  m.time_window_ms = time_window_ms;
  m.time_overlap_ms = time_overlap_ms;
  m.threads = threads;
  m.chunk_rows = chunk_rows;
  m.cancel = cancel;
  return m;
}

void ReconstructOptions::validate() const {
  try {
    if (method == ReconstructMethod::multi)
      multi_options().validate();
    else
      birmingham_options().validate();
  } catch (const OptionError& e) {
    // The method structs name their fields; the table names multi's min_used differently.
    if (method == ReconstructMethod::multi && e.option() == "min_used")
      throw OptionError("multi_min_used", e.reason());
    throw;
  }
}

std::string ReconstructOptions::to_string() const {
  return reconstruct_option_table().provenance(*this);
}

}  // namespace peptflow::reconstruct
