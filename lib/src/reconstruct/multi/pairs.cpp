// Cutpoints of one multi-tracer sample: the pairs of its lines, gated and vectorised.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "reconstruct/multi/stages.hpp"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define PEPTFLOW_MULTI_DISPATCH 1
#include <immintrin.h>
#else
#define PEPTFLOW_MULTI_DISPATCH 0
#endif

namespace peptflow::reconstruct::multi_detail {
namespace {

template <class T>
void grow(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

// Single-precision lanes for the pair kernel (GCC vector extensions): 4 floats (one SSE
// register, which every x86-64 has) in the baseline build; 16 (one AVX-512 register) in
// the x86-64-v4 clone picked at run time. Each lane computes the same IEEE operations in
// the same order (the file is compiled with -ffp-contract=off: no FMA), and lanes are
// compacted in ascending order, so both give bit-identical cutpoints.

// Spare elements after the lines and the cutpoints: the kernels read and write whole
// vectors of up to 16 lanes.
constexpr std::size_t kPad = 16;

// The 16-lane helpers are only ever inlined into the AVX-512 clone (always_inline,
// internal linkage), so the ABI of 64-byte vector arguments that GCC warns about never
// applies.
#pragma GCC diagnostic ignored "-Wpsabi"
// GCC 12's AVX-512 intrinsics pass _mm*_undefined_*() as the unused merge source, which
// -Wmaybe-uninitialized reports in the caller.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

template <std::size_t W>
struct Lanes {
  typedef float F __attribute__((vector_size(4 * W)));
  typedef std::int32_t I __attribute__((vector_size(4 * W)));
  [[gnu::always_inline]] static F load(const float* p) noexcept {
    F v;
    std::memcpy(&v, p, sizeof v);
    return v;
  }
  [[gnu::always_inline]] static F splat(float x) noexcept { return F{} + x; }
  [[gnu::always_inline]] static I iota() noexcept {
    std::int32_t a[W];
    for (std::size_t l = 0; l < W; ++l) a[l] = static_cast<std::int32_t>(l);
    I v;
    std::memcpy(&v, a, sizeof v);
    return v;
  }
};

/// Line i against lines j .. j + W - 1 (w = p_i - p_j, n = u_i x u_j): everything the
/// gates and the midpoint need, without comparisons (each ISA compares its own way).
template <std::size_t W>
struct PairLanes {
  using L = Lanes<W>;
  using F = typename L::F;
  F md2, s2min, lox, loy, loz, hix, hiy, hiz;
  F pxi, pyi, pzi, uxi, uyi, uzi;

  struct Terms {
    F uxj, uyj, uzj, wx, wy, wz;
    F s2;  ///< |n|^2 = sin^2 of the angle
    F wn;  ///< w.n: the distance between the lines is |w.n| / |n|
  };

  [[gnu::always_inline]] Terms terms(const Workspace& ws, std::size_t j) const noexcept {
    Terms r;
    r.uxj = L::load(ws.fux.data() + j), r.uyj = L::load(ws.fuy.data() + j);
    r.uzj = L::load(ws.fuz.data() + j);
    r.wx = pxi - L::load(ws.fpx.data() + j), r.wy = pyi - L::load(ws.fpy.data() + j);
    r.wz = pzi - L::load(ws.fpz.data() + j);
    const F nx = uyi * r.uzj - uzi * r.uyj;
    const F ny = uzi * r.uxj - uxi * r.uzj;
    const F nz = uxi * r.uyj - uyi * r.uxj;
    r.s2 = nx * nx + ny * ny + nz * nz;
    r.wn = r.wx * nx + r.wy * ny + r.wz * nz;
    return r;
  }

  /// Midpoint of the closest points p_i + s u_i and p_j + t u_j; `s2` is Terms::s2 where
  /// the pair passed the gates and 1 elsewhere (no division by zero).
  [[gnu::always_inline]] void midpoint(const Terms& r, F s2, F& x, F& y, F& z) const noexcept {
    const F half = L::splat(0.5f);
    const F b = uxi * r.uxj + uyi * r.uyj + uzi * r.uzj;
    const F d = uxi * r.wx + uyi * r.wy + uzi * r.wz;
    const F e = r.uxj * r.wx + r.uyj * r.wy + r.uzj * r.wz;
    const F s = (b * e - d) / s2, t = (e - b * d) / s2;
    x = half * (s * uxi + t * r.uxj) - half * r.wx + pxi;
    y = half * (s * uyi + t * r.uyj) - half * r.wy + pyi;
    z = half * (s * uzi + t * r.uzj) - half * r.wz + pzi;
  }
};

struct PairGates {
  std::size_t m, partners;
  float md2, s2min;
  const float* fov_lo;
  const float* fov_hi;
};

/// Lanes for line i (its point and direction splatted) and the gates.
template <std::size_t W>
[[gnu::always_inline]] inline PairLanes<W> lanes_for(const Workspace& ws, const PairGates& g,
                                                     std::size_t i) noexcept {
  using L = Lanes<W>;
  return PairLanes<W>{L::splat(g.md2),       L::splat(g.s2min),     L::splat(g.fov_lo[0]),
                      L::splat(g.fov_lo[1]), L::splat(g.fov_lo[2]), L::splat(g.fov_hi[0]),
                      L::splat(g.fov_hi[1]), L::splat(g.fov_hi[2]), L::splat(ws.fpx[i]),
                      L::splat(ws.fpy[i]),   L::splat(ws.fpz[i]),   L::splat(ws.fux[i]),
                      L::splat(ws.fuy[i]),   L::splat(ws.fuz[i])};
}

/// All pairs i < j of the m lines: the cutpoints that pass the gates go to ws.cx.. and
/// ws.ci/cj, in the order of (i, j); returns their number. Lanes are computed
/// unconditionally and compacted without branches (most pairs of a tracer pass, so a
/// branch per pair would mispredict often).
///
/// partners == 0: all pairs (the triangle j > i). partners = K > 0: line i pairs with
/// lines i + 1, ..., i + K modulo m (the arrays hold the lines twice, so j runs
/// contiguously up to 2m); every unordered pair at most once since K <= (m - 1) / 2.
std::size_t pair_kernel_baseline(Workspace& ws, const PairGates& g) noexcept {
  constexpr std::size_t W = 4;
  using I = Lanes<W>::I;
  const std::size_t m = g.m;
  const I lane = Lanes<W>::iota();
  std::size_t ncut = 0;
  const std::size_t iend = g.partners ? m : (m > 0 ? m - 1 : 0);
  for (std::size_t i = 0; i < iend; ++i) {
    const std::size_t jend = g.partners ? i + g.partners + 1 : m;
    const PairLanes<W> pl = lanes_for<W>(ws, g, i);
    const auto ii = static_cast<std::uint16_t>(i);
    for (std::size_t j = i + 1; j < jend; j += W) {
      Lanes<W>::F x, y, z;
      const auto r = pl.terms(ws, j);
      const I in_range = (lane + static_cast<std::int32_t>(j)) < static_cast<std::int32_t>(jend);
      const I ok = (r.wn * r.wn <= pl.md2 * r.s2) & (r.s2 >= pl.s2min) & in_range;
      pl.midpoint(r, ok ? r.s2 : Lanes<W>::splat(1.0f), x, y, z);
      const I keep = ok & (x >= pl.lox) & (x <= pl.hix) & (y >= pl.loy) & (y <= pl.hiy) &
                     (z >= pl.loz) & (z <= pl.hiz);
      for (std::size_t l = 0; l < W; ++l) {
        ws.cx[ncut] = x[l];
        ws.cy[ncut] = y[l];
        ws.cz[ncut] = z[l];
        ws.ci[ncut] = ii;
        const std::size_t jl = j + l;
        ws.cj[ncut] = static_cast<std::uint16_t>(jl >= m ? jl - m : jl);
        ncut += static_cast<std::size_t>(keep[l] & 1);
      }
    }
  }
  return ncut;
}

#if PEPTFLOW_MULTI_DISPATCH
/// Cell indices of 8 coordinates (cell_index, in double: the same IEEE operations).
__attribute__((target("arch=x86-64-v4"))) inline __m512i cell_index8(__m256 v, __m512d inv_h) {
  const __m512d u =
      _mm512_add_pd(_mm512_mul_pd(_mm512_cvtps_pd(v), inv_h), _mm512_set1_pd(kCellOffset));
  const __m512d c =
      _mm512_min_pd(_mm512_max_pd(u, _mm512_setzero_pd()), _mm512_set1_pd(2.0 * kCellOffset - 1));
  return _mm512_cvttpd_epu64(c);
}

/// The same with 16 lanes, compacted by AVX-512 compress (into a register, then one
/// unaligned store: the output arrays have kPad spare elements).
__attribute__((target("arch=x86-64-v4"))) std::size_t pair_kernel_v4(Workspace& ws,
                                                                     const PairGates& g) noexcept {
  constexpr std::size_t W = 16;
  const std::size_t m = g.m;
  const __m512i lane = reinterpret_cast<__m512i>(Lanes<W>::iota());
  const __m512i vm = _mm512_set1_epi32(static_cast<int>(m));
  std::size_t ncut = 0;
  const std::size_t iend = g.partners ? m : (m > 0 ? m - 1 : 0);
  for (std::size_t i = 0; i < iend; ++i) {
    const std::size_t jend = g.partners ? i + g.partners + 1 : m;
    const PairLanes<W> pl = lanes_for<W>(ws, g, i);
    const __m256i ii = _mm256_set1_epi16(static_cast<short>(i));
    const __m512i vjend = _mm512_set1_epi32(static_cast<int>(jend));
    for (std::size_t j = i + 1; j < jend; j += W) {
      Lanes<W>::F x, y, z;
      const auto r = pl.terms(ws, j);
      const __m512i jl = _mm512_add_epi32(lane, _mm512_set1_epi32(static_cast<int>(j)));
      const __mmask16 ok = _mm512_cmplt_epi32_mask(jl, vjend) &
                           _mm512_cmp_ps_mask(r.wn * r.wn, pl.md2 * r.s2, _CMP_LE_OQ) &
                           _mm512_cmp_ps_mask(r.s2, pl.s2min, _CMP_GE_OQ);
      pl.midpoint(r, _mm512_mask_blend_ps(ok, _mm512_set1_ps(1.0f), r.s2), x, y, z);
      const __mmask16 k =
          ok & _mm512_cmp_ps_mask(x, pl.lox, _CMP_GE_OQ) &
          _mm512_cmp_ps_mask(x, pl.hix, _CMP_LE_OQ) & _mm512_cmp_ps_mask(y, pl.loy, _CMP_GE_OQ) &
          _mm512_cmp_ps_mask(y, pl.hiy, _CMP_LE_OQ) & _mm512_cmp_ps_mask(z, pl.loz, _CMP_GE_OQ) &
          _mm512_cmp_ps_mask(z, pl.hiz, _CMP_LE_OQ);
      _mm512_storeu_ps(ws.cx.data() + ncut, _mm512_maskz_compress_ps(k, x));
      _mm512_storeu_ps(ws.cy.data() + ncut, _mm512_maskz_compress_ps(k, y));
      _mm512_storeu_ps(ws.cz.data() + ncut, _mm512_maskz_compress_ps(k, z));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(ws.ci.data() + ncut), ii);
      const __m512i jw = _mm512_mask_sub_epi32(jl, _mm512_cmpge_epi32_mask(jl, vm), jl, vm);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(ws.cj.data() + ncut),
                          _mm512_maskz_cvtepi32_epi16(0xFFFF, _mm512_maskz_compress_epi32(k, jw)));
      ncut += static_cast<std::size_t>(__builtin_popcount(k));
    }
  }
  return ncut;
}
#endif

/// Cell keys of the cutpoints (cell_key of cell_index of each coordinate): ws.ckey.
void cell_keys_baseline(Workspace& ws, std::size_t ncut, double inv_h) noexcept {
  for (std::size_t k = 0; k < ncut; ++k)
    ws.ckey[k] = cell_key(cell_index(ws.cx[k], inv_h), cell_index(ws.cy[k], inv_h),
                          cell_index(ws.cz[k], inv_h));
}

#if PEPTFLOW_MULTI_DISPATCH
/// The same, 8 at a time (reads and writes up to 7 spare elements past ncut).
__attribute__((target("arch=x86-64-v4"))) void cell_keys_v4(Workspace& ws, std::size_t ncut,
                                                            double inv_h) noexcept {
  const __m512d vh = _mm512_set1_pd(inv_h);
  for (std::size_t k = 0; k < ncut; k += 8) {
    const __m512i ix = cell_index8(_mm256_loadu_ps(ws.cx.data() + k), vh);
    const __m512i iy = cell_index8(_mm256_loadu_ps(ws.cy.data() + k), vh);
    const __m512i iz = cell_index8(_mm256_loadu_ps(ws.cz.data() + k), vh);
    _mm512_storeu_si512(
        ws.ckey.data() + k,
        _mm512_or_si512(_mm512_or_si512(_mm512_slli_epi64(ix, 42), _mm512_slli_epi64(iy, 21)), iz));
  }
}
#endif

void cell_keys(Workspace& ws, std::size_t ncut, double inv_h, Kernels kernels) noexcept {
  static_cast<void>(kernels);  // unused without dispatch
#if PEPTFLOW_MULTI_DISPATCH
  if (kernels == Kernels::best && __builtin_cpu_supports("x86-64-v4"))
    return cell_keys_v4(ws, ncut, inv_h);
#endif
  cell_keys_baseline(ws, ncut, inv_h);
}

std::size_t pair_kernel(Workspace& ws, const PairGates& g, Kernels kernels) noexcept {
  static_cast<void>(kernels);  // unused without dispatch
#if PEPTFLOW_MULTI_DISPATCH
  if (kernels == Kernels::best && __builtin_cpu_supports("x86-64-v4")) return pair_kernel_v4(ws, g);
#endif
  return pair_kernel_baseline(ws, g);
}

}  // namespace

std::size_t make_cutpoints(Workspace& ws, const Lines& lines, const MultiOptions& o,
                           MultiSummary& summary, Kernels kernels) {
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
  // kPad - 1 elements past its last partner.
  for (auto* v : {&ws.fpx, &ws.fpy, &ws.fpz, &ws.fux, &ws.fuy, &ws.fuz}) {
    grow(*v, 2 * m + kPad);
    const auto b = v->begin();
    const auto mm = static_cast<std::ptrdiff_t>(m);
    if (partners) std::copy(b, b + mm, b + mm);
    std::fill(b + (partners ? 2 * mm : mm), b + (partners ? 2 * mm : mm) + kPad, 0.0f);
  }
  for (auto* v : {&ws.cx, &ws.cy, &ws.cz}) grow(*v, max_pairs + kPad);
  grow(ws.ckey, max_pairs + kPad);
  grow(ws.ci, max_pairs + kPad);
  grow(ws.cj, max_pairs + kPad);
  const float md2 = static_cast<float>(o.max_distance_mm * o.max_distance_mm);
  const double sin_min = std::sin(o.min_angle_deg * std::numbers::pi / 180.0);
  const float s2min = static_cast<float>(std::max(sin_min * sin_min, 1e-10));
  const std::size_t ncut =
      pair_kernel(ws, PairGates{m, partners, md2, s2min, fov_lo, fov_hi}, kernels);
  cell_keys(ws, ncut, 1.0 / o.cell_mm, kernels);
  summary.cutpoints += ncut;
  return ncut;
}

}  // namespace peptflow::reconstruct::multi_detail
