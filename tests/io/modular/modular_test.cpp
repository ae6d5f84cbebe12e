// Birmingham modular camera list mode, against encode_modular (no real file exists).
#include "peptflow/io/modular.hpp"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "peptflow/core/error.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;

namespace {

// The centre of pept's set-up (mm): the crystals of the four faces are point-symmetric
// about it (y runs 0..325.5 mm, u is symmetric about 0), so lines cross it from every side.
constexpr double kSource[3] = {0.0, 162.75, 0.0};
constexpr double kTickMs = 0.001;

io::ModularOptions pept_options() {
  io::ModularOptions o;
  o.tick_ms = kTickMs;
  o.buckets = io::modular_pept_geometry();
  return o;
}

double line_distance(const std::array<double, 3>& a, const std::array<double, 3>& b,
                     const double* p) {
  const double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double w[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  const double c[3] = {d[1] * w[2] - d[2] * w[1], d[2] * w[0] - d[0] * w[2],
                       d[0] * w[1] - d[1] * w[0]};
  return std::hypot(c[0], c[1], c[2]) / std::hypot(d[0], d[1], d[2]);
}

/// Every crystal pair of pept's set-up whose line passes within `within` mm of kSource.
std::vector<io::ModularEvent> events_through_source(double within) {
  const io::ModularOptions o = pept_options();
  std::vector<io::ModularEvent> out;
  io::ModularEvent e;
  for (e.module_pair = 1; e.module_pair <= 28; ++e.module_pair)
    for (e.board = 0; e.board < 4; ++e.board) {
      const auto [ba, bb] = io::modular_buckets(e.module_pair, e.board);
      for (e.block_a = 0; e.block_a < 4; ++e.block_a)
        for (e.segment_a = 0; e.segment_a < 8; ++e.segment_a)
          for (e.plane_a = 0; e.plane_a < 4; ++e.plane_a) {
            const auto pa = io::modular_crystal(ba, e.block_a, e.segment_a, e.plane_a, o);
            if (!pa) continue;
            for (e.block_b = 0; e.block_b < 4; ++e.block_b)
              for (e.segment_b = 0; e.segment_b < 8; ++e.segment_b)
                for (e.plane_b = 0; e.plane_b < 4; ++e.plane_b) {
                  const auto pb = io::modular_crystal(bb, e.block_b, e.segment_b, e.plane_b, o);
                  if (pb && line_distance(*pa, *pb, kSource) < within) out.push_back(e);
                }
          }
    }
  return out;
}

/// `count` events drawn from `pool`, 2 to 30 ticks apart (no filler words needed).
std::vector<io::ModularEvent> draw(const std::vector<io::ModularEvent>& pool, std::size_t count,
                                   std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, pool.size() - 1);
  std::uniform_int_distribution<std::uint64_t> gap(1, 15);
  std::vector<io::ModularEvent> out;
  std::uint64_t tick = 100;
  for (std::size_t i = 0; i < count; ++i) {
    io::ModularEvent e = pool[pick(rng)];
    e.tick = tick;
    tick += 2 * gap(rng);
    out.push_back(e);
  }
  return out;
}

fs::path write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  test::write_file(path, std::string(bytes.begin(), bytes.end()));
  return path;
}

}  // namespace

TEST_CASE("modular module pairs map to pept's bucket table", "[io][modular]") {
  CHECK(io::modular_buckets(1, 0) == std::array<std::uint32_t, 2>{0, 5});
  CHECK(io::modular_buckets(7, 0) == std::array<std::uint32_t, 2>{0, 11});
  CHECK(io::modular_buckets(8, 0) == std::array<std::uint32_t, 2>{1, 6});
  CHECK(io::modular_buckets(21, 0) == std::array<std::uint32_t, 2>{2, 13});
  CHECK(io::modular_buckets(28, 0) == std::array<std::uint32_t, 2>{3, 14});
  CHECK(io::modular_buckets(4, 1) == std::array<std::uint32_t, 2>{0, 24});
  CHECK(io::modular_buckets(4, 2) == std::array<std::uint32_t, 2>{16, 8});
  CHECK(io::modular_buckets(4, 3) == std::array<std::uint32_t, 2>{16, 24});
  // pept's u runs from -158.375 to +158.375 mm; bucket 0 is the +x face at y = 285 mm.
  const io::ModularOptions o = pept_options();
  CHECK(io::modular_crystal(0, 0, 7, 0, o).value() == std::array<double, 3>{250, 285, 158.375});
  CHECK(io::modular_crystal(8, 3, 0, 2, o).value() == std::array<double, 3>{-250, 312, 158.375});
  CHECK(!io::modular_crystal(5, 0, 0, 0, o));
}

TEST_CASE("modular words decode to the encoded crystals and times", "[io][modular]") {
  const auto pool = events_through_source(3.0);
  REQUIRE(pool.size() > 100);
  std::vector<io::ModularEvent> in = draw(pool, 3000, 1);
  // A gap of 64 ticks before event 10: two filler words (at +30 and +60 ticks).
  const std::uint64_t shift = in[9].tick + 64 - in[10].tick;
  for (std::size_t i = 10; i < in.size(); ++i) in[i].tick += shift;
  const fs::path path = write_bytes(test::fresh_dir("modular_decode") / "run.dat",
                                    io::encode_modular(in, "Modular camera, test run", 500));
  CHECK(io::detect_format(path) == io::Format::modular);
  io::ReadOptions ro;
  ro.modular = pept_options();
  auto reader = io::open_lors({path}, ro);
  CHECK(reader->info().header_text == "Modular camera, test run");
  CHECK(reader->info().format == io::Format::modular);
  LorBatch out, chunk;
  while (reader->next(chunk, 333)) out.append(chunk);
  REQUIRE(out.size() == in.size());
  const io::ReadCounters c = reader->counters();
  CHECK(c.at("words: invalid module pair") == 2);
  CHECK(c.at("records: buffer markers") == 7);  // 3002 words in buffers of 500
  for (std::size_t i = 0; i < in.size(); ++i) {
    const auto [ba, bb] = io::modular_buckets(in[i].module_pair, in[i].board);
    const auto pa =
        *io::modular_crystal(ba, in[i].block_a, in[i].segment_a, in[i].plane_a, ro.modular);
    const auto pb =
        *io::modular_crystal(bb, in[i].block_b, in[i].segment_b, in[i].plane_b, ro.modular);
    CHECK(out(i, LorBatch::t) ==
          Approx(static_cast<double>(in[i].tick - in[0].tick) * kTickMs).margin(1e-12));
    for (int k = 0; k < 3; ++k) {
      REQUIRE(out(i, LorBatch::x1 + k) == pa[k]);
      REQUIRE(out(i, LorBatch::x2 + k) == pb[k]);
    }
  }
}

TEST_CASE("a modular point source reconstructs to its place", "[io][modular][reconstruct]") {
  const auto pool = events_through_source(1.5);
  INFO(pool.size() << " crystal pairs");
  const std::vector<io::ModularEvent> in = draw(pool, 2000, 2);
  const fs::path path =
      write_bytes(test::fresh_dir("modular_source") / "src.dat", io::encode_modular(in));
  io::ReadOptions ro;
  ro.format = io::Format::modular;
  ro.modular = pept_options();
  const LorBatch lors = io::read_all_lors({path}, ro);
  reconstruct::BirminghamOptions bo;
  bo.sample_size = 1000;
  bo.overlap = 0;
  const LocationBatch loc = reconstruct::birmingham(lors, bo);
  REQUIRE(loc.size() == 2);
  for (std::size_t i = 0; i < loc.size(); ++i) {
    // Every line passes within 1.5 mm of the source (crystal centres, no blur); on this
    // lattice those are the 1024 mirror pairs, which pass through it: the fit lands on it
    // to rounding. A crystal misplaced by the decoder moves lines by >= 6.25 mm (one
    // segment), so 0.2 mm fails on any such error.
    const double d =
        std::hypot(loc(i, LocationBatch::x) - kSource[0], loc(i, LocationBatch::y) - kSource[1],
                   loc(i, LocationBatch::z) - kSource[2]);
    INFO("sample " << i << ": " << d << " mm from the source");
    CHECK(d < 0.2);
  }
}

TEST_CASE("modular events without geometry and bad pairs are counted", "[io][modular]") {
  std::vector<io::ModularEvent> in(5);
  for (std::size_t i = 0; i < in.size(); ++i) in[i].tick = 2 * i;
  in[0].module_pair = 1;   // buckets (0, 5): 5 has no geometry
  in[1].module_pair = 29;  // above 28
  in[2].module_pair = 0;
  in[3].module_pair = 4;  // (0, 8): placed
  in[4].module_pair = 63;
  const fs::path path =
      write_bytes(test::fresh_dir("modular_counts") / "c.dat", io::encode_modular(in));
  auto reader = io::open_modular(path, pept_options());
  LorBatch out;
  REQUIRE(reader->next(out, 100));
  CHECK(out.size() == 1);
  CHECK(out(0, LorBatch::t) == Approx(3 * 2 * kTickMs));
  const io::ReadCounters c = reader->counters();
  CHECK(c.at("words: invalid module pair") == 3);
  CHECK(c.at("events: bucket without geometry") == 1);
}

TEST_CASE("bad modular files and options are errors naming the file and byte", "[io][modular]") {
  const fs::path dir = test::fresh_dir("modular_bad");
  std::vector<io::ModularEvent> in(4);
  for (std::size_t i = 0; i < in.size(); ++i) in[i].tick = 2 * i, in[i].module_pair = 4;
  const std::vector<std::uint8_t> good = io::encode_modular(in);
  auto error_of = [&](std::vector<std::uint8_t> bytes) -> std::string {
    const fs::path p = write_bytes(dir / "bad.dat", bytes);
    try {
      io::read_all_lors({p}, [] {
        io::ReadOptions ro;
        ro.format = io::Format::modular;
        ro.modular = pept_options();
        return ro;
      }());
    } catch (const InputError& e) {
      CHECK(e.path() == p.string());
      return e.what();
    }
    return "";
  };
  CHECK_THAT(error_of({good.begin(), good.begin() + 700}),
             Catch::Contains("byte 700") && Catch::Contains("1000-byte header"));
  std::vector<std::uint8_t> magic = good;
  magic[1000] = 0xFF;
  CHECK_THAT(error_of(magic), Catch::Contains("byte 1000") && Catch::Contains("0xFACEFAFF"));
  std::vector<std::uint8_t> partial = good;
  partial.push_back(1), partial.push_back(2);
  CHECK_THAT(error_of(partial), Catch::Contains(fmt::format("byte {}", good.size())) &&
                                    Catch::Contains("partial word"));

  const fs::path ok = write_bytes(dir / "ok.dat", good);
  io::ModularOptions no_tick = pept_options();
  no_tick.tick_ms = 0;
  CHECK_THROWS_WITH(io::open_modular(ok, no_tick), Catch::Contains("modular.tick_ms"));
  io::ModularOptions no_geometry = pept_options();
  no_geometry.buckets.clear();
  CHECK_THROWS_WITH(io::open_modular(ok, no_geometry), Catch::Contains("modular.geometry"));
  CHECK(io::read_all_lors({ok},
                          [] {
                            io::ReadOptions ro;
                            ro.modular = pept_options();
                            return ro;
                          }())
            .size() == 4);
}

TEST_CASE("modular geometry files", "[io][modular]") {
  const fs::path dir = test::fresh_dir("modular_geometry");
  std::string text = "# bucket ox oy oz ux uy uz vx vy vz\n";
  for (const auto& b : io::modular_pept_geometry())
    text += fmt::format("{} {} {} {} {} {} {} {} {} {}\n", b.bucket, b.origin[0], b.origin[1],
                        b.origin[2], 2 * b.u_axis[0], 2 * b.u_axis[1], 2 * b.u_axis[2], b.v_axis[0],
                        b.v_axis[1], b.v_axis[2]);
  test::write_file(dir / "pept.geom", text);
  const auto g = io::read_modular_geometry(dir / "pept.geom");
  const auto p = io::modular_pept_geometry();
  REQUIRE(g.size() == p.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    CHECK(g[i].bucket == p[i].bucket);
    CHECK(g[i].origin == p[i].origin);
    CHECK(g[i].u_axis == p[i].u_axis);  // normalised
  }
  auto error_of = [&](const std::string& body) -> std::string {
    test::write_file(dir / "bad.geom", body);
    try {
      io::read_modular_geometry(dir / "bad.geom");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  CHECK_THAT(error_of("0 1 2 3 0 0 1 0 1 0\n\n40 1 2 3 0 0 1 0 1 0\n"),
             Catch::Contains("bad.geom:3:") && Catch::Contains("0..31"));
  CHECK_THAT(error_of("0 1 2 3 0 0 1 0 1\n"), Catch::Contains("bad.geom:1: expected 10 numbers"));
  CHECK_THAT(error_of("0 1 2 3 0 0 0 0 1 0\n"), Catch::Contains("zero vector"));
  CHECK_THAT(error_of("0 1 2 3 0 0 1 0 1 0\n0 1 2 3 0 0 1 0 1 0\n"),
             Catch::Contains("bad.geom:2:") && Catch::Contains("twice"));
  CHECK_THAT(error_of("# nothing\n"), Catch::Contains("no bucket"));
}
