// One sample: lines -> cutpoints -> dense cells -> clusters -> locations.
#include "reconstruct/multi/sample.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

namespace peptflow::reconstruct::multi_detail {
namespace {

constexpr std::size_t kMaxCandidates = 64;  // clusters refined per sample, at most
// Sigma clipping never drops what lies within 1e-6 mm (squared here): far below any
// detector's resolution, far above rounding; without it, exact data would be clipped on
// rounding noise.
constexpr double kClipFloor2 = 1e-12;

template <class T>
void grow(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

/// Packs integer cell coordinates (each in [0, 2^21)) into one key.
inline std::uint64_t cell_key(std::uint64_t ix, std::uint64_t iy, std::uint64_t iz) noexcept {
  return (ix << 42) | (iy << 21) | iz;
}

inline std::size_t hash_slot(std::uint64_t key, unsigned bits) noexcept {
  return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> (64 - bits));
}

/// Cells of one sample: key -> dense id (0, 1, ... in order of first use) through an
/// open-addressing table kept between samples (generation stamps: no clearing), kept at
/// most half full (doubling), so it stays as small as the number of occupied cells.
class CellGrid {
 public:
  explicit CellGrid(Workspace& ws) : ws_(ws) {
    if (ws_.table.empty()) {
      ws_.table.assign(4096, Slot{});
      ws_.stamp = 0;
    }
    bits_ = 0;
    while ((std::size_t{1} << bits_) < ws_.table.size()) ++bits_;
    if (++ws_.stamp == 0) {  // wrapped: clear once every 2^32 samples
      std::fill(ws_.table.begin(), ws_.table.end(), Slot{});
      ws_.stamp = 1;
    }
    ws_.cell_key.clear();
    ws_.cell_count.clear();
  }

  /// Id of the cell `key`, adding it when absent.
  std::uint32_t insert(std::uint64_t key) {
    const std::size_t mask = ws_.table.size() - 1;
    std::size_t s = hash_slot(key, bits_);
    for (;;) {
      Slot& c = ws_.table[s];
      if (c.stamp != ws_.stamp) {
        const auto id = static_cast<std::uint32_t>(ws_.cell_key.size());
        c = Slot{key, ws_.stamp, id};
        ws_.cell_key.push_back(key);
        ws_.cell_count.push_back(0);
        if (2 * ws_.cell_key.size() > ws_.table.size()) grow();
        return id;
      }
      if (c.key == key) return c.id;
      s = (s + 1) & mask;
    }
  }

  /// Id of the cell `key`, or -1.
  std::int64_t find(std::uint64_t key) const {
    const std::size_t mask = ws_.table.size() - 1;
    std::size_t s = hash_slot(key, bits_);
    for (;;) {
      const Slot& c = ws_.table[s];
      if (c.stamp != ws_.stamp) return -1;
      if (c.key == key) return c.id;
      s = (s + 1) & mask;
    }
  }

 private:
  void grow() {
    ws_.table.assign(2 * ws_.table.size(), Slot{});
    ++bits_;
    ws_.stamp = 1;
    const std::size_t mask = ws_.table.size() - 1;
    for (std::uint32_t id = 0; id < ws_.cell_key.size(); ++id) {
      std::size_t s = hash_slot(ws_.cell_key[id], bits_);
      while (ws_.table[s].stamp == ws_.stamp) s = (s + 1) & mask;
      ws_.table[s] = Slot{ws_.cell_key[id], ws_.stamp, id};
    }
  }

  Workspace& ws_;
  unsigned bits_ = 0;
};

inline void unpack(std::uint64_t key, std::uint64_t& ix, std::uint64_t& iy, std::uint64_t& iz) {
  constexpr std::uint64_t m21 = (std::uint64_t{1} << 21) - 1;
  ix = (key >> 42) & m21;
  iy = (key >> 21) & m21;
  iz = key & m21;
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
  const double n = static_cast<double>(ws.selected.size());
  f.t = tsum / n;
  f.x = c.x() + ref.x();
  f.y = c.y() + ref.y();
  f.z = c.z() + ref.z();
  f.error = std::sqrt(sum2 / n);
  f.n_used = ws.selected.size();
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
  const double n = static_cast<double>(ws.selected.size());
  f.t = tsum / n;
  f.x = c.x() + ref.x();
  f.y = c.y() + ref.y();
  f.z = c.z() + ref.z();
  f.error = std::sqrt(sum2 / n);
  f.n_used = ws.selected.size();
  return c.allFinite() && std::isfinite(f.t);
}

// Single-precision lanes for the pair kernel (GCC/Clang vector extensions: 4 floats, one
// SSE register, which every x86-64 has; other targets get their native equivalent).
constexpr std::size_t kLanes = 4;
typedef float VecF __attribute__((vector_size(16)));
typedef std::int32_t VecI __attribute__((vector_size(16)));

inline VecF load(const float* p) noexcept {
  VecF v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline VecF splat(float x) noexcept { return VecF{x, x, x, x}; }

/// All pairs i < j of the m lines: the cutpoints that pass the gates go to ws.cx.. and
/// ws.ci/cj; returns their number. The gate needs no division or sqrt:
/// distance^2 = (w.n)^2 / |n|^2 <= max_distance^2, |n|^2 = sin^2(angle) >= s2min. Lanes
/// are computed unconditionally and compacted without branches (most pairs of a tracer
/// pass, so a branch per pair would mispredict often).
///
/// partners == 0: all pairs (the triangle j > i). partners = K > 0: line i pairs with
/// lines i + 1, ..., i + K modulo m (the arrays hold the lines twice, so j runs
/// contiguously up to 2m); every unordered pair at most once since K <= (m - 1) / 2.
std::size_t pair_kernel(Workspace& ws, std::size_t m, std::size_t partners, float md2, float s2min,
                        const float* fov_lo, const float* fov_hi) noexcept {
  const float* px = ws.fpx.data();
  const float* py = ws.fpy.data();
  const float* pz = ws.fpz.data();
  const float* ux = ws.fux.data();
  const float* uy = ws.fuy.data();
  const float* uz = ws.fuz.data();
  float* cx = ws.cx.data();
  float* cy = ws.cy.data();
  float* cz = ws.cz.data();
  std::uint16_t* ci = ws.ci.data();
  std::uint16_t* cj = ws.cj.data();
  const VecF vmd2 = splat(md2), vs2min = splat(s2min), one = splat(1.0f), half = splat(0.5f);
  const VecF lox = splat(fov_lo[0]), loy = splat(fov_lo[1]), loz = splat(fov_lo[2]);
  const VecF hix = splat(fov_hi[0]), hiy = splat(fov_hi[1]), hiz = splat(fov_hi[2]);
  const VecI lane{0, 1, 2, 3};
  std::size_t ncut = 0;
  const std::size_t iend = partners ? m : (m > 0 ? m - 1 : 0);
  for (std::size_t i = 0; i < iend; ++i) {
    const std::size_t jend = partners ? i + partners + 1 : m;
    const auto jend_i = static_cast<std::int32_t>(jend);
    const VecF pxi = splat(px[i]), pyi = splat(py[i]), pzi = splat(pz[i]);
    const VecF uxi = splat(ux[i]), uyi = splat(uy[i]), uzi = splat(uz[i]);
    const auto ii = static_cast<std::uint16_t>(i);
    for (std::size_t j = i + 1; j < jend; j += kLanes) {
      const VecF uxj = load(ux + j), uyj = load(uy + j), uzj = load(uz + j);
      const VecF wx = pxi - load(px + j), wy = pyi - load(py + j), wz = pzi - load(pz + j);
      const VecF nx = uyi * uzj - uzi * uyj;
      const VecF ny = uzi * uxj - uxi * uzj;
      const VecF nz = uxi * uyj - uyi * uxj;
      const VecF s2 = nx * nx + ny * ny + nz * nz;
      const VecF wn = wx * nx + wy * ny + wz * nz;
      const VecI in_range = (lane + static_cast<std::int32_t>(j)) < jend_i;
      const VecI ok = (wn * wn <= vmd2 * s2) & (s2 >= vs2min) & in_range;
      const VecF safe_s2 = ok ? s2 : one;
      const VecF b = uxi * uxj + uyi * uyj + uzi * uzj;
      const VecF d = uxi * wx + uyi * wy + uzi * wz;
      const VecF e = uxj * wx + uyj * wy + uzj * wz;
      // Closest points p_i + s u_i and p_j + t u_j (w = p_i - p_j).
      const VecF s = (b * e - d) / safe_s2, t = (e - b * d) / safe_s2;
      const VecF x = half * (s * uxi + t * uxj) - half * wx + pxi;
      const VecF y = half * (s * uyi + t * uyj) - half * wy + pyi;
      const VecF z = half * (s * uzi + t * uzj) - half * wz + pzi;
      const VecI keep =
          ok & (x >= lox) & (x <= hix) & (y >= loy) & (y <= hiy) & (z >= loz) & (z <= hiz);
      for (std::size_t l = 0; l < kLanes; ++l) {
        cx[ncut] = x[l];
        cy[ncut] = y[l];
        cz[ncut] = z[l];
        ci[ncut] = ii;
        const std::size_t jl = j + l;
        cj[ncut] = static_cast<std::uint16_t>(jl >= m ? jl - m : jl);
        ncut += static_cast<std::size_t>(keep[l] & 1);
      }
    }
  }
  return ncut;
}

}  // namespace

void process_sample(LorView lors, const SampleRows& rows, const MultiOptions& o, Workspace& ws,
                    std::vector<Found>& out, MultiSummary& summary) {
  ++summary.samples;
  const std::size_t n = rows.count;
  // --- Lines: check, centre, unit directions. -------------------------------------------
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  double lo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                  std::numeric_limits<double>::infinity()};
  double hi[3] = {-lo[0], -lo[1], -lo[2]};
  for (std::size_t k = 0; k < n; ++k) {
    const double* r = lors.data() + (rows.first + k * rows.stride) * 7;
    for (int c = 0; c < 7; ++c)
      if (!std::isfinite(r[c])) {
        ++summary.samples_non_finite;
        ++summary.samples_without_cluster;
        ++summary.samples_by_locations[0];
        return;
      }
    for (int c = 0; c < 3; ++c) {
      ref(c) += 0.5 * (r[1 + c] + r[4 + c]);
      lo[c] = std::min({lo[c], r[1 + c], r[4 + c]});
      hi[c] = std::max({hi[c], r[1 + c], r[4 + c]});
    }
  }
  if (n > 0) ref /= static_cast<double>(n);
  for (auto* v : {&ws.px, &ws.py, &ws.pz, &ws.ux, &ws.uy, &ws.uz, &ws.t}) grow(*v, n);
  for (auto* v : {&ws.fpx, &ws.fpy, &ws.fpz, &ws.fux, &ws.fuy, &ws.fuz}) grow(*v, n);
  std::size_t m = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double* r = lors.data() + (rows.first + k * rows.stride) * 7;
    const Eigen::Vector3d a(r[1] - ref.x(), r[2] - ref.y(), r[3] - ref.z());
    const Eigen::Vector3d d(r[4] - r[1], r[5] - r[2], r[6] - r[3]);
    const double len = d.norm();
    if (!(len >= o.min_lor_length_mm)) {
      ++summary.zero_length_lors;
      continue;
    }
    const Eigen::Vector3d u = d / len;
    const Eigen::Vector3d p = a - u * u.dot(a);  // the line's point closest to `ref`
    ws.px[m] = p.x(), ws.py[m] = p.y(), ws.pz[m] = p.z();
    ws.ux[m] = u.x(), ws.uy[m] = u.y(), ws.uz[m] = u.z();
    ws.fpx[m] = static_cast<float>(p.x()), ws.fpy[m] = static_cast<float>(p.y());
    ws.fpz[m] = static_cast<float>(p.z());
    ws.fux[m] = static_cast<float>(u.x()), ws.fuy[m] = static_cast<float>(u.y());
    ws.fuz[m] = static_cast<float>(u.z());
    ws.t[m] = r[0];
    ++m;
  }

  // --- Cutpoints: all pairs, vectorised gate, then midpoints of the pairs kept. ---------
  float fov_lo[3], fov_hi[3];
  for (int c = 0; c < 3; ++c) {
    const double a = o.fov_set ? o.fov_min[static_cast<std::size_t>(c)] : lo[c];
    const double b = o.fov_set ? o.fov_max[static_cast<std::size_t>(c)] : hi[c];
    fov_lo[c] = static_cast<float>(a - ref(c));
    fov_hi[c] = static_cast<float>(b - ref(c));
  }
  // Partners per line: all pairs unless max_partners caps them below (m - 1) / 2.
  const std::size_t partners =
      (o.max_partners > 0 && m > 2 && o.max_partners <= (m - 1) / 2) ? o.max_partners : 0;
  const std::size_t max_pairs = partners ? m * partners : (m > 1 ? m * (m - 1) / 2 : 0);
  summary.pairs += max_pairs;
  // The lines twice (cyclic partners), then lane padding: the kernel reads up to
  // kLanes - 1 elements past its last partner.
  for (auto* v : {&ws.fpx, &ws.fpy, &ws.fpz, &ws.fux, &ws.fuy, &ws.fuz}) {
    grow(*v, 2 * m + kLanes);
    const auto b = v->begin();
    const auto mm = static_cast<std::ptrdiff_t>(m);
    if (partners) std::copy(b, b + mm, b + mm);
    std::fill(b + (partners ? 2 * mm : mm), b + (partners ? 2 * mm : mm) + kLanes, 0.0f);
  }
  for (auto* v : {&ws.cx, &ws.cy, &ws.cz}) grow(*v, max_pairs + kLanes);
  grow(ws.ci, max_pairs + kLanes);
  grow(ws.cj, max_pairs + kLanes);
  const float md2 = static_cast<float>(o.max_distance_mm * o.max_distance_mm);
  const double sin_min = std::sin(o.min_angle_deg * std::numbers::pi / 180.0);
  const float s2min = static_cast<float>(std::max(sin_min * sin_min, 1e-10));
  const std::size_t ncut = pair_kernel(ws, m, partners, md2, s2min, fov_lo, fov_hi);
  summary.cutpoints += ncut;

  // --- Grid of cells: cutpoints per cell. -----------------------------------------------
  CellGrid grid(ws);
  grow(ws.ccell, ncut);
  // Cell indices by truncation of a positive offset coordinate (floor without libm);
  // cutpoints beyond +-2^20 cells (only possible without a field of view) share the edge.
  const double inv_h = 1.0 / o.cell_mm;
  constexpr double kOffset = 1 << 20;
  auto index = [&](float v) {
    return static_cast<std::uint64_t>(
        std::clamp(static_cast<double>(v) * inv_h + kOffset, 0.0, 2.0 * kOffset - 1));
  };
  for (std::size_t k = 0; k < ncut; ++k) {
    const std::uint32_t id =
        grid.insert(cell_key(index(ws.cx[k]), index(ws.cy[k]), index(ws.cz[k])));
    ws.ccell[k] = id;
    ++ws.cell_count[id];
  }
  const std::size_t ncells = ws.cell_key.size();
  std::uint32_t fullest = 0;
  for (std::uint32_t c : ws.cell_count) fullest = std::max(fullest, c);

  // --- Clusters: 26-connected components of dense cells. --------------------------------
  const auto dense = std::max<std::uint32_t>(
      static_cast<std::uint32_t>(o.min_cell_points),
      static_cast<std::uint32_t>(std::ceil(o.cell_fraction * static_cast<double>(fullest))));
  ws.component_size.clear();
  ws.comp_begin.clear();
  ws.comp_end.clear();
  ws.comp_cells.clear();
  ws.adj.clear();
  ws.cell_component.assign(ncells, -1);
  grow(ws.adj_begin, ncells);
  grow(ws.adj_end, ncells);
  for (std::uint32_t c0 = 0; c0 < ncells; ++c0) {
    if (ws.cell_count[c0] < dense || ws.cell_component[c0] >= 0) continue;
    const auto id = static_cast<std::int32_t>(ws.component_size.size());
    std::uint64_t size = 0;
    ws.comp_begin.push_back(ws.comp_cells.size());
    ws.stack.clear();
    ws.stack.push_back(c0);
    ws.cell_component[c0] = id;
    while (!ws.stack.empty()) {
      const std::uint32_t c = ws.stack.back();
      ws.stack.pop_back();
      size += ws.cell_count[c];
      ws.comp_cells.push_back(c);
      // Dense neighbours are recorded (adjacency) for the density levels below.
      ws.adj_begin[c] = static_cast<std::uint32_t>(ws.adj.size());
      std::uint64_t ix, iy, iz;
      unpack(ws.cell_key[c], ix, iy, iz);
      for (std::uint64_t x = ix - 1; x != ix + 2; ++x)
        for (std::uint64_t y = iy - 1; y != iy + 2; ++y)
          for (std::uint64_t z = iz - 1; z != iz + 2; ++z) {
            if (x >= (std::uint64_t{1} << 21) || y >= (std::uint64_t{1} << 21) ||
                z >= (std::uint64_t{1} << 21))
              continue;  // off the grid's edge (unsigned wrap-around included)
            const std::int64_t q = grid.find(cell_key(x, y, z));
            if (q < 0 || static_cast<std::uint32_t>(q) == c) continue;
            const auto qc = static_cast<std::size_t>(q);
            if (ws.cell_count[qc] < dense) continue;
            ws.adj.push_back(static_cast<std::uint32_t>(qc));
            if (ws.cell_component[qc] >= 0) continue;
            ws.cell_component[qc] = id;
            ws.stack.push_back(static_cast<std::uint32_t>(qc));
          }
      ws.adj_end[c] = static_cast<std::uint32_t>(ws.adj.size());
    }
    ws.comp_end.push_back(ws.comp_cells.size());
    ws.component_size.push_back(size);
  }

  // --- Density levels (HDBSCAN-like): a cluster that falls apart into two or more
  // substantial pieces at a higher density (split_levels x its own fullest cell) is
  // replaced by the pieces, which are examined in turn. Over-splitting is harmless: the
  // pieces of one tracer refine to the same point and merge (merge_distance_mm); a weak
  // tracer next to a strong one is kept because the base level is low. ------------------
  grow(ws.cell_sub, ncells);
  for (std::size_t w = 0; w < ws.component_size.size(); ++w) {
    if (ws.component_size[w] < 2 * o.min_cluster_cutpoints) continue;
    const std::size_t cb = ws.comp_begin[w], ce = ws.comp_end[w];
    std::uint32_t peak = 0;
    for (std::size_t k = cb; k < ce; ++k) peak = std::max(peak, ws.cell_count[ws.comp_cells[k]]);
    for (double f : o.split_levels) {
      const auto level = std::max<std::uint32_t>(
          dense + 1, static_cast<std::uint32_t>(std::ceil(f * static_cast<double>(peak))));
      for (std::size_t k = cb; k < ce; ++k) ws.cell_sub[ws.comp_cells[k]] = -1;
      ws.sub_cells.clear();
      ws.sub_begin.clear();
      ws.sub_size.clear();
      for (std::size_t k = cb; k < ce; ++k) {
        const std::uint32_t c0 = ws.comp_cells[k];
        if (ws.cell_count[c0] < level || ws.cell_sub[c0] >= 0) continue;
        const auto sid = static_cast<std::int32_t>(ws.sub_size.size());
        ws.sub_begin.push_back(ws.sub_cells.size());
        std::uint64_t size = 0;
        ws.stack.clear();
        ws.stack.push_back(c0);
        ws.cell_sub[c0] = sid;
        while (!ws.stack.empty()) {
          const std::uint32_t c = ws.stack.back();
          ws.stack.pop_back();
          size += ws.cell_count[c];
          ws.sub_cells.push_back(c);
          for (std::uint32_t e = ws.adj_begin[c]; e < ws.adj_end[c]; ++e) {
            const std::uint32_t q = ws.adj[e];
            if (ws.cell_component[q] != static_cast<std::int32_t>(w) || ws.cell_count[q] < level ||
                ws.cell_sub[q] >= 0)
              continue;
            ws.cell_sub[q] = sid;
            ws.stack.push_back(q);
          }
        }
        ws.sub_size.push_back(size);
      }
      ws.sub_begin.push_back(ws.sub_cells.size());
      if (ws.sub_size.size() < 2) continue;
      std::uint64_t biggest = 0;
      for (auto sz : ws.sub_size) biggest = std::max(biggest, sz);
      const auto substantial = std::max<std::uint64_t>(
          o.min_cluster_cutpoints,
          static_cast<std::uint64_t>(std::ceil(o.cluster_fraction * static_cast<double>(biggest))));
      std::size_t pieces = 0;
      for (auto sz : ws.sub_size) pieces += sz >= substantial;
      if (pieces < 2) continue;
      // Split: the substantial pieces become components; the rest of w is dropped.
      for (std::size_t k = cb; k < ce; ++k) ws.cell_component[ws.comp_cells[k]] = -1;
      ws.component_size[w] = 0;
      for (std::size_t p = 0; p < ws.sub_size.size(); ++p) {
        if (ws.sub_size[p] < substantial) continue;
        const auto id = static_cast<std::int32_t>(ws.component_size.size());
        ws.comp_begin.push_back(ws.comp_cells.size());
        for (std::size_t k = ws.sub_begin[p]; k < ws.sub_begin[p + 1]; ++k) {
          ws.comp_cells.push_back(ws.sub_cells[k]);
          ws.cell_component[ws.sub_cells[k]] = id;
        }
        ws.comp_end.push_back(ws.comp_cells.size());
        ws.component_size.push_back(ws.sub_size[p]);
      }
      break;
    }
  }
  std::uint64_t largest = 0;
  for (auto s : ws.component_size) largest = std::max(largest, s);
  const auto min_size = std::max<std::uint64_t>(
      o.min_cluster_cutpoints,
      static_cast<std::uint64_t>(std::ceil(o.cluster_fraction * static_cast<double>(largest))));
  ws.candidates.clear();
  for (std::size_t c = 0; c < ws.component_size.size(); ++c)
    if (ws.component_size[c] >= min_size) ws.candidates.push_back(static_cast<std::uint32_t>(c));
  // Most cutpoints first; ties by discovery order (deterministic).
  std::stable_sort(ws.candidates.begin(), ws.candidates.end(),
                   [&](std::uint32_t a, std::uint32_t b) {
                     return ws.component_size[a] > ws.component_size[b];
                   });
  if (ws.candidates.size() > kMaxCandidates) ws.candidates.resize(kMaxCandidates);
  summary.clusters_found += ws.candidates.size();
  const std::size_t nc = ws.candidates.size();
  ws.component_rank.assign(ws.component_size.size(), -1);
  for (std::size_t r = 0; r < nc; ++r)
    ws.component_rank[ws.candidates[r]] = static_cast<std::int32_t>(r);

  // --- Votes: the lines behind each cluster's cutpoints. --------------------------------
  // Cluster rank of each cell (-1: not in a candidate cluster).
  for (std::int32_t& c : ws.cell_component)
    c = c >= 0 ? ws.component_rank[static_cast<std::size_t>(c)] : -1;
  if (o.refine == Refine::lors) {
    ws.votes.assign(nc * m, 0);
    for (std::size_t k = 0; k < ncut; ++k) {
      const std::int32_t r = ws.cell_component[ws.ccell[k]];
      if (r < 0) continue;
      std::uint32_t* v = ws.votes.data() + static_cast<std::size_t>(r) * m;
      ++v[ws.ci[k]];
      ++v[ws.cj[k]];
    }
  } else {
    grow(ws.ccluster, ncut);
    for (std::size_t k = 0; k < ncut; ++k)
      ws.ccluster[k] = static_cast<std::int16_t>(ws.cell_component[ws.ccell[k]]);
  }

  // --- Locations: refine, merge neighbours, keep at most `tracers`. ---------------------
  ws.found.clear();
  ws.line_owner.assign(m, -1);
  const double merge2 = o.merge_distance_mm * o.merge_distance_mm;
  for (std::size_t r = 0; r < nc; ++r) {
    Found f{};
    const bool ok = o.refine == Refine::lors ? refine_lors(ws, m, r, o, ref, f)
                                             : refine_cutpoints(ws, ncut, r, o, ref, f);
    if (!ok) {
      ++summary.clusters_failed;
      continue;
    }
    f.cutpoints = ws.component_size[ws.candidates[r]];
    bool merged = false;
    for (const Found& g : ws.found) {
      const double dx = f.x - g.x, dy = f.y - g.y, dz = f.z - g.z;
      if (dx * dx + dy * dy + dz * dz < merge2) {
        merged = true;
        break;
      }
    }
    if (!merged && o.refine == Refine::lors) {
      // A fragment of a tracer's cloud is fitted with that tracer's lines.
      std::size_t shared = 0;
      for (std::uint32_t k : ws.selected) shared += ws.line_owner[k] >= 0;
      merged = static_cast<double>(shared) >
               o.merge_shared_fraction * static_cast<double>(ws.selected.size());
    }
    if (merged) {
      ++summary.clusters_merged;
      continue;
    }
    if (o.tracers > 0 && ws.found.size() >= o.tracers) {
      ++summary.clusters_dropped;
      continue;
    }
    f.cluster = ws.found.size();
    if (o.refine == Refine::lors)
      for (std::uint32_t k : ws.selected)
        if (ws.line_owner[k] < 0) ws.line_owner[k] = static_cast<std::int32_t>(f.cluster);
    ws.found.push_back(f);
  }
  const std::size_t first_out = out.size();
  out.insert(out.end(), ws.found.begin(), ws.found.end());
  // Keep cluster rank as tie-break: stable sort by time.
  std::stable_sort(out.begin() + static_cast<std::ptrdiff_t>(first_out), out.end(),
                   [](const Found& a, const Found& b) { return a.t < b.t; });
  summary.locations += ws.found.size();
  if (ws.found.empty()) ++summary.samples_without_cluster;
  ++summary.samples_by_locations[std::min<std::size_t>(ws.found.size(), 7)];
}

}  // namespace peptflow::reconstruct::multi_detail
