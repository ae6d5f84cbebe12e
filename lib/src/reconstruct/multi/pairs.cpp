// Cutpoints of one multi-tracer sample: the pairs of its lines, gated and vectorised.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "reconstruct/multi/stages.hpp"

namespace peptflow::reconstruct::multi_detail {
namespace {

template <class T>
void grow(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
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

std::size_t make_cutpoints(Workspace& ws, const Lines& lines, const MultiOptions& o,
                           MultiSummary& summary) {
  const std::size_t m = lines.m;
  float fov_lo[3], fov_hi[3];
  for (int c = 0; c < 3; ++c) {
    const double a = o.fov_set ? o.fov_min[static_cast<std::size_t>(c)] : lines.lo[c];
    const double b = o.fov_set ? o.fov_max[static_cast<std::size_t>(c)] : lines.hi[c];
    fov_lo[c] = static_cast<float>(a - lines.ref(c));
    fov_hi[c] = static_cast<float>(b - lines.ref(c));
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
  return ncut;
}

}  // namespace peptflow::reconstruct::multi_detail
