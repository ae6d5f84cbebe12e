// The vectorised clones of the multi-tracer pair kernel and cell keys (AVX-512 where the
// processor has it) must give the same cutpoints, bit for bit, as the portable 4-lane
// baseline: the output may not depend on the processor. Where the processor has no
// AVX-512 both runs take the baseline and the test still checks the cutpoints' geometry.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>

#include "reconstruct/multi/sample.hpp"
#include "reconstruct/multi/stages.hpp"

using namespace peptflow;
using namespace peptflow::reconstruct;
using namespace peptflow::reconstruct::multi_detail;

namespace {

/// m lines through a point near the origin (blurred by `sigma` mm) or, with probability
/// `corrupt`, anywhere in a 600 mm box; centred frame, unit directions, as prepare_lines
/// leaves them.
void random_lines(Workspace& ws, std::size_t m, double sigma, double corrupt, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-300.0, 300.0), p01(0.0, 1.0);
  for (auto* v : {&ws.fpx, &ws.fpy, &ws.fpz, &ws.fux, &ws.fuy, &ws.fuz}) v->assign(m, 0.0f);
  for (std::size_t k = 0; k < m; ++k) {
    double d[3] = {g(rng), g(rng), g(rng)};
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double a[3];
    const bool bad = p01(rng) < corrupt;
    for (int c = 0; c < 3; ++c) a[c] = bad ? u(rng) : sigma * g(rng);
    const double dot = (a[0] * d[0] + a[1] * d[1] + a[2] * d[2]) / (n * n);
    ws.fpx[k] = static_cast<float>(a[0] - dot * d[0]);
    ws.fpy[k] = static_cast<float>(a[1] - dot * d[1]);
    ws.fpz[k] = static_cast<float>(a[2] - dot * d[2]);
    ws.fux[k] = static_cast<float>(d[0] / n);
    ws.fuy[k] = static_cast<float>(d[1] / n);
    ws.fuz[k] = static_cast<float>(d[2] / n);
  }
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b, std::size_t n) {
  return a.size() >= n && b.size() >= n && std::memcmp(a.data(), b.data(), n * sizeof(T)) == 0;
}

}  // namespace

TEST_CASE("multi pair kernel: every clone gives the baseline's cutpoints bit for bit", "[multi]") {
  // Sample sizes around the lane widths (4, 16) and partner counts: all pairs (K = 0 or
  // K >= (m - 1) / 2) and cyclic partners, with and without a field of view.
  for (std::size_t m : {2u, 3u, 17u, 33u, 200u, 301u})
    for (std::size_t partners : {0u, 7u, 50u})
      for (bool fov : {false, true}) {
        Workspace best, base;
        random_lines(best, m, 4.0, 0.3, 1000 * m + partners);
        random_lines(base, m, 4.0, 0.3, 1000 * m + partners);
        MultiOptions o;
        o.max_partners = partners;
        o.fov_set = fov;
        o.fov_min = {-100.0, -100.0, -100.0};
        o.fov_max = {100.0, 100.0, 50.0};
        Lines lines;
        lines.m = m;
        for (int c = 0; c < 3; ++c) lines.lo[c] = -300.0, lines.hi[c] = 300.0;
        MultiSummary s1, s2;
        const std::size_t n1 = make_cutpoints(best, lines, o, s1, Kernels::best);
        const std::size_t n2 = make_cutpoints(base, lines, o, s2, Kernels::baseline);
        INFO("m " << m << " partners " << partners << " fov " << fov);
        REQUIRE(n1 == n2);
        CHECK(s1.pairs == s2.pairs);
        // 70 % of the lines pass within ~4 mm of the origin: 49 % of the pairs are two such
        // lines, which miss each other by N(0, 4 sqrt(2) mm) along their normal, so 84 % of
        // them pass the 8 mm gate (and ~97 % the 5 degree angle): ~40 % of all pairs.
        if (m >= 33 && !fov) CHECK(n1 > s1.pairs / 4);
        CHECK(same_bits(best.cx, base.cx, n1));
        CHECK(same_bits(best.cy, base.cy, n1));
        CHECK(same_bits(best.cz, base.cz, n1));
        CHECK(same_bits(best.ci, base.ci, n1));
        CHECK(same_bits(best.cj, base.cj, n1));
        CHECK(same_bits(best.ckey, base.ckey, n1));
        // Every cutpoint of a distinct pair (i != j) inside the field of view.
        for (std::size_t k = 0; k < n1; ++k) {
          REQUIRE(base.ci[k] != base.cj[k]);
          if (fov) REQUIRE(std::abs(base.cz[k]) <= 100.0f);
        }
      }
}
