// The multi-tracer method's floor on a location's lines (MultiOptions::used_fraction): a
// small, compact cluster (a fragment of a tracer's cloud, or a chance crossing of a few
// corrupt lines) gives a location fitted with few lines and is dropped; a tracer with a
// fifth of the strongest one's activity is kept. Exact lines (no blur) through three
// points make every count known.
#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <random>
#include <vector>

#include "peptflow/reconstruct/multi.hpp"

using namespace peptflow;
using namespace peptflow::reconstruct;
using Eigen::Vector3d;

namespace {

constexpr std::size_t kLines = 300;
const Vector3d kA(200, 250, 300), kB(400, 250, 300), kC(300, 120, 300);

/// One sample of kLines LoRs between the faces z = 0 and z = 600 (600 x 500 mm): by
/// position i, i % 10 in {1, 3, 7, 9} through A (strong), i % 10 == 5 through C (a fifth
/// of A's lines: each C line meets the next two C lines among its 20 partners), the rest
/// corrupt (uniform endpoints), except i in [120, 132): 12 consecutive lines through B
/// (all their 66 pairs are partners: more cutpoints than C, far fewer lines).
LorBatch three_points(std::uint64_t seed, std::size_t& na, std::size_t& nc) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  LorBatch b;
  na = nc = 0;
  for (std::size_t i = 0; i < kLines; ++i) {
    const double t = 0.05 * static_cast<double>(i);
    const std::size_t r = i % 10;
    const Vector3d* p = nullptr;
    if (i >= 120 && i < 132)
      p = &kB;
    else if (r == 1 || r == 3 || r == 7 || r == 9)
      p = &kA, ++na;
    else if (r == 5)
      p = &kC, ++nc;
    if (!p) {
      b.push_back({t, 600 * u(rng), 500 * u(rng), 0.0, 600 * u(rng), 500 * u(rng), 600.0});
      continue;
    }
    // Through p at mid-depth: endpoints mirrored about p, within 100 mm of it on x and y.
    const double dx = 200 * u(rng) - 100, dy = 200 * u(rng) - 100;
    b.push_back({t, p->x() + dx, p->y() + dy, 0.0, p->x() - dx, p->y() - dy, 600.0});
  }
  return b;
}

/// Index of the row within 1e-3 mm of p, or -1.
int row_at(const LocationBatch& loc, const Vector3d& p) {
  for (std::size_t i = 0; i < loc.size(); ++i)
    if ((Vector3d(loc(i, 1), loc(i, 2), loc(i, 3)) - p).norm() < 1e-3) return static_cast<int>(i);
  return -1;
}

}  // namespace

TEST_CASE("locations with few lines against the strongest are dropped", "[multi]") {
  std::size_t na = 0, nc = 0;
  const LorBatch lors = three_points(7, na, nc);
  REQUIRE(na == 115);  // 120 minus the five that B replaced (121, ..., 131)
  REQUIRE(nc == 29);
  MultiOptions o;
  o.threads = 1;
  o.sample_size = kLines;
  o.max_partners = 20;
  SECTION("without the floor: three locations, B with its 12 lines") {
    o.used_fraction = 0;
    MultiSummary s;
    const LocationBatch loc = multi_tracer(lors, o, &s);
    REQUIRE(loc.size() == 3);
    CHECK(s.clusters_weak == 0);
    const int a = row_at(loc, kA), b = row_at(loc, kB), c = row_at(loc, kC);
    REQUIRE((a >= 0 && b >= 0 && c >= 0));
    CHECK(loc(static_cast<std::size_t>(a), 5) == 115);  // exact lines: every one used
    CHECK(loc(static_cast<std::size_t>(b), 5) == 12);
    CHECK(loc(static_cast<std::size_t>(c), 5) == 29);
  }
  SECTION("the default floor 0.15 x 115 = 17.3 lines drops B (12), keeps C (29)") {
    MultiSummary s;
    const LocationBatch loc = multi_tracer(lors, o, &s);
    REQUIRE(loc.size() == 2);
    CHECK(s.clusters_weak == 1);
    CHECK(row_at(loc, kA) >= 0);
    CHECK(row_at(loc, kC) >= 0);
    CHECK(row_at(loc, kB) < 0);
  }
  SECTION("tracers = 2: B ranks before C by cutpoints, but the floor leaves C its slot") {
    o.tracers = 2;
    MultiSummary s;
    const LocationBatch loc = multi_tracer(lors, o, &s);
    REQUIRE(loc.size() == 2);
    CHECK(row_at(loc, kC) >= 0);
    o.used_fraction = 0;
    MultiSummary s0;
    const LocationBatch loc0 = multi_tracer(lors, o, &s0);
    REQUIRE(loc0.size() == 2);
    CHECK(row_at(loc0, kB) >= 0);
    CHECK(row_at(loc0, kC) < 0);
    CHECK(s0.clusters_dropped == 1);
  }
}
