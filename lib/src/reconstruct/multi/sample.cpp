// One sample: lines -> cutpoints -> dense cells -> clusters -> locations.
#include "reconstruct/multi/sample.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace peptflow::reconstruct::multi_detail {
namespace {

constexpr std::size_t kMaxCandidates = 64;  // clusters refined per sample, at most

template <class T>
void grow(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

/// Packs integer cell coordinates (each clamped to +-2^20) into one key.
inline std::uint64_t cell_key(std::int64_t ix, std::int64_t iy, std::int64_t iz) noexcept {
  constexpr std::int64_t lim = (std::int64_t{1} << 20) - 1;
  auto pack = [lim](std::int64_t v) {
    return static_cast<std::uint64_t>(std::clamp(v, -lim, lim) + lim);
  };
  return (pack(ix) << 42) | (pack(iy) << 21) | pack(iz);
}

inline std::size_t hash_slot(std::uint64_t key, unsigned bits) noexcept {
  return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> (64 - bits));
}

struct Hash {
  Workspace& ws;
  unsigned bits;
  std::size_t mask;

  /// Slot of `key`, inserting it when absent.
  std::uint32_t insert(std::uint64_t key) {
    std::size_t s = hash_slot(key, bits);
    for (;;) {
      Cell& c = ws.table[s];
      if (c.stamp != ws.stamp) {
        c = Cell{key, ws.stamp, 0, -1};
        ws.used.push_back(static_cast<std::uint32_t>(s));
        return static_cast<std::uint32_t>(s);
      }
      if (c.key == key) return static_cast<std::uint32_t>(s);
      s = (s + 1) & mask;
    }
  }
  /// Slot of `key`, or -1.
  std::int64_t find(std::uint64_t key) const {
    std::size_t s = hash_slot(key, bits);
    for (;;) {
      const Cell& c = ws.table[s];
      if (c.stamp != ws.stamp) return -1;
      if (c.key == key) return static_cast<std::int64_t>(s);
      s = (s + 1) & mask;
    }
  }
};

inline void unpack(std::uint64_t key, std::int64_t& ix, std::int64_t& iy, std::int64_t& iz) {
  constexpr std::int64_t lim = (std::int64_t{1} << 20) - 1;
  constexpr std::uint64_t m21 = (std::uint64_t{1} << 21) - 1;
  ix = static_cast<std::int64_t>((key >> 42) & m21) - lim;
  iy = static_cast<std::int64_t>((key >> 21) & m21) - lim;
  iz = static_cast<std::int64_t>(key & m21) - lim;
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
    const double lim2 = o.clip_factor * o.clip_factor * rms2;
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
    const double lim2 = o.clip_factor * o.clip_factor * sum2 /
                        static_cast<double>(ws.selected.size());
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

}  // namespace

void process_sample(const LorBatch& lors, const SampleRows& rows, const MultiOptions& o,
                    Workspace& ws, std::vector<Found>& out, MultiSummary& summary) {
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
  grow(ws.mask, n);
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
  const std::size_t max_pairs = m > 1 ? m * (m - 1) / 2 : 0;
  summary.pairs += max_pairs;
  for (auto* v : {&ws.cx, &ws.cy, &ws.cz}) grow(*v, max_pairs);
  grow(ws.ci, max_pairs);
  grow(ws.cj, max_pairs);
  const float md2 = static_cast<float>(o.max_distance_mm * o.max_distance_mm);
  const double sin_min = std::sin(o.min_angle_deg * std::numbers::pi / 180.0);
  const float s2min = static_cast<float>(std::max(sin_min * sin_min, 1e-10));
  std::size_t ncut = 0;
  {
    const float* __restrict px = ws.fpx.data();
    const float* __restrict py = ws.fpy.data();
    const float* __restrict pz = ws.fpz.data();
    const float* __restrict ux = ws.fux.data();
    const float* __restrict uy = ws.fuy.data();
    const float* __restrict uz = ws.fuz.data();
    std::uint8_t* __restrict mk = ws.mask.data();
    float* __restrict cx = ws.cx.data();
    float* __restrict cy = ws.cy.data();
    float* __restrict cz = ws.cz.data();
    for (std::size_t i = 0; i + 1 < m; ++i) {
      const float pxi = px[i], pyi = py[i], pzi = pz[i];
      const float uxi = ux[i], uyi = uy[i], uzi = uz[i];
      // Gate without division or sqrt: distance^2 = (w.n)^2 / |n|^2 <= max_distance^2.
      for (std::size_t j = i + 1; j < m; ++j) {
        const float nx = uyi * uz[j] - uzi * uy[j];
        const float ny = uzi * ux[j] - uxi * uz[j];
        const float nz = uxi * uy[j] - uyi * ux[j];
        const float s2 = nx * nx + ny * ny + nz * nz;
        const float wn = (pxi - px[j]) * nx + (pyi - py[j]) * ny + (pzi - pz[j]) * nz;
        mk[j] = static_cast<std::uint8_t>((wn * wn <= md2 * s2) & (s2 >= s2min));
      }
      for (std::size_t j = i + 1; j < m; ++j) {
        if (!mk[j]) continue;
        const float wx = pxi - px[j], wy = pyi - py[j], wz = pzi - pz[j];
        const float b = uxi * ux[j] + uyi * uy[j] + uzi * uz[j];
        const float d = uxi * wx + uyi * wy + uzi * wz;
        const float e = ux[j] * wx + uy[j] * wy + uz[j] * wz;
        const float nx = uyi * uz[j] - uzi * uy[j];
        const float ny = uzi * ux[j] - uxi * uz[j];
        const float nz = uxi * uy[j] - uyi * ux[j];
        const float inv = 1.0f / (nx * nx + ny * ny + nz * nz);
        const float s = (b * e - d) * inv, t = (e - b * d) * inv;
        const float x = 0.5f * (pxi + s * uxi + px[j] + t * ux[j]);
        const float y = 0.5f * (pyi + s * uyi + py[j] + t * uy[j]);
        const float z = 0.5f * (pzi + s * uzi + pz[j] + t * uz[j]);
        if (x < fov_lo[0] || x > fov_hi[0] || y < fov_lo[1] || y > fov_hi[1] || z < fov_lo[2] ||
            z > fov_hi[2])
          continue;
        cx[ncut] = x, cy[ncut] = y, cz[ncut] = z;
        ws.ci[ncut] = static_cast<std::uint16_t>(i);
        ws.cj[ncut] = static_cast<std::uint16_t>(j);
        ++ncut;
      }
    }
  }
  summary.cutpoints += ncut;

  // --- Grid of cells: counts per cell (hash with generation stamps). --------------------
  unsigned bits = 6;
  while ((std::size_t{1} << bits) < 2 * ncut + 2) ++bits;
  if (ws.table.size() < (std::size_t{1} << bits)) {
    ws.table.assign(std::size_t{1} << bits, Cell{});
    ws.stamp = 0;
  }
  // Use the whole table (at least 2^bits slots) so probe chains stay short.
  while ((std::size_t{1} << (bits + 1)) <= ws.table.size()) ++bits;
  if (++ws.stamp == 0) {  // wrapped: clear once every 2^32 samples
    std::fill(ws.table.begin(), ws.table.end(), Cell{});
    ws.stamp = 1;
  }
  Hash hash{ws, bits, (std::size_t{1} << bits) - 1};
  ws.used.clear();
  grow(ws.cslot, ncut);
  const float inv_h = static_cast<float>(1.0 / o.cell_mm);
  std::uint32_t fullest = 0;
  for (std::size_t k = 0; k < ncut; ++k) {
    const auto key = cell_key(static_cast<std::int64_t>(std::floor(ws.cx[k] * inv_h)),
                              static_cast<std::int64_t>(std::floor(ws.cy[k] * inv_h)),
                              static_cast<std::int64_t>(std::floor(ws.cz[k] * inv_h)));
    const std::uint32_t s = hash.insert(key);
    ws.cslot[k] = s;
    fullest = std::max(fullest, ++ws.table[s].count);
  }

  // --- Clusters: 26-connected components of dense cells. --------------------------------
  const auto dense = std::max<std::uint32_t>(
      static_cast<std::uint32_t>(o.min_cell_points),
      static_cast<std::uint32_t>(std::ceil(o.cell_fraction * static_cast<double>(fullest))));
  ws.component_size.clear();
  for (std::uint32_t s0 : ws.used) {
    if (ws.table[s0].count < dense || ws.table[s0].component >= 0) continue;
    const auto id = static_cast<std::int32_t>(ws.component_size.size());
    std::uint64_t size = 0;
    ws.stack.clear();
    ws.stack.push_back(s0);
    ws.table[s0].component = id;
    while (!ws.stack.empty()) {
      const std::uint32_t s = ws.stack.back();
      ws.stack.pop_back();
      size += ws.table[s].count;
      std::int64_t ix, iy, iz;
      unpack(ws.table[s].key, ix, iy, iz);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            const std::int64_t q = hash.find(cell_key(ix + dx, iy + dy, iz + dz));
            if (q < 0) continue;
            Cell& c = ws.table[static_cast<std::size_t>(q)];
            if (c.count < dense || c.component >= 0) continue;
            c.component = id;
            ws.stack.push_back(static_cast<std::uint32_t>(q));
          }
    }
    ws.component_size.push_back(size);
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
  std::stable_sort(ws.candidates.begin(), ws.candidates.end(), [&](std::uint32_t a, std::uint32_t b) {
    return ws.component_size[a] > ws.component_size[b];
  });
  if (ws.candidates.size() > kMaxCandidates) ws.candidates.resize(kMaxCandidates);
  summary.clusters_found += ws.candidates.size();
  const std::size_t nc = ws.candidates.size();
  ws.component_rank.assign(ws.component_size.size(), -1);
  for (std::size_t r = 0; r < nc; ++r) ws.component_rank[ws.candidates[r]] = static_cast<std::int32_t>(r);

  // --- Votes: the lines behind each cluster's cutpoints. --------------------------------
  grow(ws.ccluster, ncut);
  if (o.refine == Refine::lors) {
    ws.votes.assign(nc * m, 0);
  }
  for (std::size_t k = 0; k < ncut; ++k) {
    const std::int32_t comp = ws.table[ws.cslot[k]].component;
    const std::int32_t r = comp >= 0 ? ws.component_rank[static_cast<std::size_t>(comp)] : -1;
    ws.ccluster[k] = static_cast<std::int16_t>(r);
    if (r >= 0 && o.refine == Refine::lors) {
      ++ws.votes[static_cast<std::size_t>(r) * m + ws.ci[k]];
      ++ws.votes[static_cast<std::size_t>(r) * m + ws.cj[k]];
    }
  }

  // --- Locations: refine, merge neighbours, keep at most `tracers`. ---------------------
  ws.found.clear();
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
    if (merged) {
      ++summary.clusters_merged;
      continue;
    }
    if (o.tracers > 0 && ws.found.size() >= o.tracers) {
      ++summary.clusters_dropped;
      continue;
    }
    f.cluster = ws.found.size();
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
