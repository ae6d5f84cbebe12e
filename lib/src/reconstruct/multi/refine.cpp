// Locations of one multi-tracer sample: each cluster's lines vote, their least-squares
// point is sigma-clipped (or the cluster's cutpoints are averaged), neighbours merge.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "reconstruct/multi/stages.hpp"

namespace peptflow::reconstruct::multi_detail {
namespace {

// Sigma clipping never drops what lies within 1e-6 mm (squared here): far below any
// detector's resolution, far above rounding; without it, exact data would be clipped on
// rounding noise.
constexpr double kClipFloor2 = 1e-12;

template <class T>
void grow(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

/// Least-squares point of lines `idx` (centred frame): minimises the sum of squared
/// perpendicular distances. False when the lines are (nearly) parallel.
bool fit_point(const Workspace& ws, const std::vector<std::uint32_t>& idx, Eigen::Vector3d& c) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::uint32_t k : idx) {
    const Eigen::Vector3d u(ws.ux[k], ws.uy[k], ws.uz[k]);
    const Eigen::Vector3d p(ws.px[k], ws.py[k], ws.pz[k]);
    const Eigen::Matrix3d m = Eigen::Matrix3d::Identity() - u * u.transpose();
    a += m;
    b += m * p;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(a);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  if (!(ev(0) > 1e-6 * ev(2))) return false;
  c = es.eigenvectors() * ((es.eigenvectors().transpose() * b).cwiseQuotient(ev));
  return c.allFinite();
}

inline double line_distance2(const Workspace& ws, std::uint32_t k, const Eigen::Vector3d& c) {
  const double wx = c.x() - ws.px[k], wy = c.y() - ws.py[k], wz = c.z() - ws.pz[k];
  const double d = wx * ws.ux[k] + wy * ws.uy[k] + wz * ws.uz[k];
  return std::max(0.0, wx * wx + wy * wy + wz * wz - d * d);
}

/// f from a selection of `count` items: their summed times and squared distances from the
/// centre c (relative to ref).
void set_found(Found& f, double tsum, double sum2, std::size_t count, const Eigen::Vector3d& c,
               const Eigen::Vector3d& ref) {
  const double n = static_cast<double>(count);
  f.t = tsum / n;
  f.x = c.x() + ref.x();
  f.y = c.y() + ref.y();
  f.z = c.z() + ref.z();
  f.error = std::sqrt(sum2 / n);
  f.n_used = count;
}

/// Refine::lors for candidate r. False if the fit fails.
bool refine_lors(Workspace& ws, std::size_t m, std::size_t r, const MultiOptions& o,
                 const Eigen::Vector3d& ref, Found& f) {
  const std::uint32_t* v = &ws.votes[r * m];
  std::uint32_t most = 0;
  for (std::size_t i = 0; i < m; ++i) most = std::max(most, v[i]);
  const auto need = std::max<std::uint32_t>(
      2, static_cast<std::uint32_t>(std::ceil(o.vote_fraction * static_cast<double>(most))));
  ws.selected.clear();
  for (std::size_t i = 0; i < m; ++i)
    if (v[i] >= need) ws.selected.push_back(static_cast<std::uint32_t>(i));
  if (ws.selected.size() < o.min_used) return false;
  Eigen::Vector3d c;
  if (!fit_point(ws, ws.selected, c)) return false;
  double sum2 = 0;
  for (std::size_t it = 0;; ++it) {
    sum2 = 0;
    for (std::uint32_t k : ws.selected) sum2 += line_distance2(ws, k, c);
    if (it == o.clip_iterations) break;
    const double rms2 = sum2 / static_cast<double>(ws.selected.size());
    const double lim2 = std::max(o.clip_factor * o.clip_factor * rms2, kClipFloor2);
    ws.kept.clear();
    for (std::uint32_t k : ws.selected)
      if (line_distance2(ws, k, c) <= lim2) ws.kept.push_back(k);
    if (ws.kept.size() == ws.selected.size() || ws.kept.size() < o.min_used) break;
    Eigen::Vector3d c2;
    if (!fit_point(ws, ws.kept, c2)) break;
    ws.selected.swap(ws.kept);
    c = c2;
  }
  double tsum = 0;
  for (std::uint32_t k : ws.selected) tsum += ws.t[k];
  set_found(f, tsum, sum2, ws.selected.size(), c, ref);
  return std::isfinite(f.t) && std::isfinite(f.error);
}

/// Refine::cutpoints for candidate r (cutpoints with ccluster == r).
bool refine_cutpoints(Workspace& ws, std::size_t ncut, std::size_t r, const MultiOptions& o,
                      const Eigen::Vector3d& ref, Found& f) {
  ws.selected.clear();
  for (std::size_t k = 0; k < ncut; ++k)
    if (ws.ccluster[k] == static_cast<std::int16_t>(r))
      ws.selected.push_back(static_cast<std::uint32_t>(k));
  if (ws.selected.size() < o.min_used) return false;
  auto mean = [&](const std::vector<std::uint32_t>& idx) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (std::uint32_t k : idx) s += Eigen::Vector3d(ws.cx[k], ws.cy[k], ws.cz[k]);
    return Eigen::Vector3d(s / static_cast<double>(idx.size()));
  };
  auto d2 = [&](std::uint32_t k, const Eigen::Vector3d& c) {
    return (Eigen::Vector3d(ws.cx[k], ws.cy[k], ws.cz[k]) - c).squaredNorm();
  };
  Eigen::Vector3d c = mean(ws.selected);
  double sum2 = 0;
  for (std::size_t it = 0;; ++it) {
    sum2 = 0;
    for (std::uint32_t k : ws.selected) sum2 += d2(k, c);
    if (it == o.clip_iterations) break;
    const double lim2 =
        std::max(o.clip_factor * o.clip_factor * sum2 / static_cast<double>(ws.selected.size()),
                 kClipFloor2);
    ws.kept.clear();
    for (std::uint32_t k : ws.selected)
      if (d2(k, c) <= lim2) ws.kept.push_back(k);
    if (ws.kept.size() == ws.selected.size() || ws.kept.size() < o.min_used) break;
    ws.selected.swap(ws.kept);
    c = mean(ws.selected);
  }
  double tsum = 0;
  for (std::uint32_t k : ws.selected) tsum += 0.5 * (ws.t[ws.ci[k]] + ws.t[ws.cj[k]]);
  set_found(f, tsum, sum2, ws.selected.size(), c, ref);
  return c.allFinite() && std::isfinite(f.t);
}

/// The lines behind each candidate's cutpoints: ws.votes (Refine::lors, nc x m counts)
/// or each cutpoint's candidate rank ws.ccluster (Refine::cutpoints).
void cast_votes(Workspace& ws, std::size_t m, std::size_t ncut, std::size_t nc,
                const MultiOptions& o) {
  if (o.refine == Refine::lors) {
    // Row nc takes the votes of cutpoints outside every candidate (a branch on that would
    // mispredict often). Neighbouring cutpoints share their line i (the pair order) and
    // often their cell: counted into kCopies histograms in turn, so that increments of one
    // count do not wait on each other (a chain of dependent read-modify-writes), summed.
    constexpr std::size_t kCopies = 4;
    const std::size_t rows = (nc + 1) * m;
    ws.votes.assign(kCopies * rows, 0);
    std::uint32_t* votes = ws.votes.data();
    const std::int32_t* rank = ws.cell_component.data();
    const std::uint32_t* cell = ws.ccell.data();
    const std::uint16_t* ci = ws.ci.data();
    const std::uint16_t* cj = ws.cj.data();
    for (std::size_t k = 0; k < ncut; ++k) {
      const std::int32_t r = rank[cell[k]];
      const std::size_t row = r < 0 ? nc : static_cast<std::size_t>(r);
      std::uint32_t* v = votes + (k % kCopies) * rows + row * m;
      ++v[ci[k]];
      ++v[cj[k]];
    }
    for (std::size_t c = 1; c < kCopies; ++c)
      for (std::size_t e = 0; e < nc * m; ++e) votes[e] += votes[c * rows + e];
  } else {
    grow(ws.ccluster, ncut);
    for (std::size_t k = 0; k < ncut; ++k)
      ws.ccluster[k] = static_cast<std::int16_t>(ws.cell_component[ws.ccell[k]]);
  }
}

/// True when f is a tracer already found: within merge_distance_mm of a kept location, or
/// (Refine::lors) fitted mostly with lines a kept location used.
bool is_duplicate(const Workspace& ws, const Found& f, const MultiOptions& o) {
  const double merge2 = o.merge_distance_mm * o.merge_distance_mm;
  for (const Found& g : ws.found) {
    const double dx = f.x - g.x, dy = f.y - g.y, dz = f.z - g.z;
    if (dx * dx + dy * dy + dz * dz < merge2) return true;
  }
  if (o.refine != Refine::lors) return false;
  // A fragment of a tracer's cloud is fitted with that tracer's lines.
  std::size_t shared = 0;
  for (std::uint32_t k : ws.selected) shared += ws.line_owner[k] >= 0;
  return static_cast<double>(shared) >
         o.merge_shared_fraction * static_cast<double>(ws.selected.size());
}

/// Refine::lors: drops the locations fitted with fewer than used_fraction x the lines of
/// the sample's strongest location (fragments of a tracer's cloud, chance crossings of
/// corrupt lines), then keeps the first `tracers` (most cutpoints first); renumbers.
void keep_strong(Workspace& ws, const MultiOptions& o, MultiSummary& summary) {
  if (o.refine == Refine::lors && o.used_fraction > 0) {
    std::size_t most = 0;
    for (const Found& g : ws.found) most = std::max(most, g.n_used);
    const double floor = o.used_fraction * static_cast<double>(most);
    const auto weak = std::remove_if(ws.found.begin(), ws.found.end(), [&](const Found& g) {
      return static_cast<double>(g.n_used) < floor;
    });
    summary.clusters_weak += static_cast<std::uint64_t>(ws.found.end() - weak);
    ws.found.erase(weak, ws.found.end());
  }
  if (o.tracers > 0 && ws.found.size() > o.tracers) {
    summary.clusters_dropped += ws.found.size() - o.tracers;
    ws.found.resize(o.tracers);
  }
  for (std::size_t k = 0; k < ws.found.size(); ++k) ws.found[k].cluster = k;
}

}  // namespace

void locate_clusters(Workspace& ws, const Lines& lines, std::size_t ncut, std::size_t nc,
                     const MultiOptions& o, MultiSummary& summary) {
  const std::size_t m = lines.m;
  cast_votes(ws, m, ncut, nc, o);
  ws.found.clear();
  ws.line_owner.assign(m, -1);
  for (std::size_t r = 0; r < nc; ++r) {
    Found f{};
    const bool ok = o.refine == Refine::lors ? refine_lors(ws, m, r, o, lines.ref, f)
                                             : refine_cutpoints(ws, ncut, r, o, lines.ref, f);
    if (!ok) {
      ++summary.clusters_failed;
      continue;
    }
    f.cutpoints = ws.component_size[ws.candidates[r]];
    if (is_duplicate(ws, f, o)) {
      ++summary.clusters_merged;
      continue;
    }
    if (o.refine == Refine::lors)
      for (std::uint32_t k : ws.selected)
        if (ws.line_owner[k] < 0) ws.line_owner[k] = static_cast<std::int32_t>(ws.found.size());
    ws.found.push_back(f);
  }
  keep_strong(ws, o, summary);
}

}  // namespace peptflow::reconstruct::multi_detail
