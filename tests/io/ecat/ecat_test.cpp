// Siemens ECAT HR++ list mode, against encode_ecat (no real file was available).
#include "peptflow/io/ecat.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;

namespace {

constexpr double kSource[3] = {30.0, -45.0, 12.0};  // mm, inside the ring's field of view

/// `count` LoRs through kSource, one every 0.01 ms, endpoints on the ring's cylinder
/// (radius + depth of interaction), inside the axial extent of the rings.
LorBatch lors_through_source(std::size_t count, std::uint64_t seed) {
  const io::EcatOptions o;
  const double r = o.ring_radius_mm + o.depth_of_interaction_mm;
  const double half_z = o.ring_spacing_mm * (o.rings - 1) / 2.0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), phi(0.0, 2 * M_PI);
  LorBatch b;
  while (b.size() < count) {
    const double cz = 0.25 * u(rng), a = phi(rng), s = std::sqrt(1 - cz * cz);
    const double d[3] = {s * std::cos(a), s * std::sin(a), cz};
    // |p + t d|_xy = r: t^2 (dx^2+dy^2) + 2 t (px dx + py dy) + px^2 + py^2 - r^2 = 0.
    const double A = d[0] * d[0] + d[1] * d[1];
    const double B = kSource[0] * d[0] + kSource[1] * d[1];
    const double C = kSource[0] * kSource[0] + kSource[1] * kSource[1] - r * r;
    const double disc = std::sqrt(B * B - A * C);
    const double t1 = (-B + disc) / A, t2 = (-B - disc) / A;
    const double z1 = kSource[2] + t1 * d[2], z2 = kSource[2] + t2 * d[2];
    if (std::abs(z1) > half_z || std::abs(z2) > half_z) continue;
    b.push_back({0.01 * static_cast<double>(b.size()), kSource[0] + t1 * d[0],
                 kSource[1] + t1 * d[1], z1, kSource[0] + t2 * d[0], kSource[1] + t2 * d[1], z2});
  }
  return b;
}

fs::path write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  test::write_file(path, std::string(bytes.begin(), bytes.end()));
  return path;
}

}  // namespace

TEST_CASE("HR++ events decode to detector pairs on the ring", "[io][ecat]") {
  const LorBatch in = lors_through_source(2000, 1);
  const fs::path dir = test::fresh_dir("ecat_decode");
  const fs::path path = write_bytes(dir / "scan_1.lm", io::encode_ecat(in));
  CHECK(io::detect_format(path) == io::Format::ecat);
  auto reader = io::open_lors({path});
  LorBatch out, chunk;
  while (reader->next(chunk, 777)) out.append(chunk);
  REQUIRE(out.size() == in.size());
  CHECK(reader->counters().at("records: time marks") == 20);  // 0 .. 19.99 ms
  const io::EcatOptions o;
  const double r = o.ring_radius_mm + o.depth_of_interaction_mm;
  // Detector pitch: tangential 2 pi r / N = 4.57 mm, axial 4.85 mm: every decoded endpoint
  // is within half a pitch of the true one on each axis (the pair may come swapped).
  const double tol = 0.5 * std::hypot(2 * M_PI * r / 576, 4.85) + 1e-9;
  for (std::size_t i = 0; i < out.size(); ++i) {
    CHECK(out(i, LorBatch::t) == std::floor(in(i, LorBatch::t)));
    CHECK(std::hypot(out(i, LorBatch::x1), out(i, LorBatch::y1)) == Approx(r));
    auto dist = [&](int a, int b) {
      return std::hypot(out(i, a) - in(i, b), out(i, a + 1) - in(i, b + 1),
                        out(i, a + 2) - in(i, b + 2));
    };
    const double same = std::max(dist(1, 1), dist(4, 4));
    const double swapped = std::max(dist(1, 4), dist(4, 1));
    REQUIRE(std::min(same, swapped) <= tol);
  }
}

TEST_CASE("an HR++ point source reconstructs to its place", "[io][ecat][reconstruct]") {
  const LorBatch in = lors_through_source(4000, 2);
  const fs::path path =
      write_bytes(test::fresh_dir("ecat_source") / "src_1.lm", io::encode_ecat(in));
  const LorBatch lors = io::read_all_lors({path});
  reconstruct::BirminghamOptions bo;
  bo.sample_size = 1000;
  bo.overlap = 0;
  const LocationBatch loc = reconstruct::birmingham(lors, bo);
  REQUIRE(loc.size() == 4);
  for (std::size_t i = 0; i < loc.size(); ++i) {
    // Snapping to detectors blurs each line by ~pitch / sqrt(12) ~ 1.4 mm; a fit of 500 lines
    // is good to ~0.1 mm per axis, so 0.5 mm is several sigma.
    const double d =
        std::hypot(loc(i, LocationBatch::x) - kSource[0], loc(i, LocationBatch::y) - kSource[1],
                   loc(i, LocationBatch::z) - kSource[2]);
    INFO("sample " << i << ": " << d << " mm from the source");
    CHECK(d < 0.5);
  }
}

TEST_CASE("HR++ parts, randoms and skipped records are counted", "[io][ecat]") {
  const LorBatch in = lors_through_source(1000, 3);
  std::vector<bool> randoms(in.size());
  for (std::size_t i = 0; i < randoms.size(); i += 10) randoms[i] = true;
  std::vector<std::uint8_t> bytes = io::encode_ecat(in, {}, randoms);
  // An event before any time mark, and one with a ring beyond the 48th (block ring 7).
  std::vector<std::uint8_t> prefix = {0x00, 0x00, 0x00, 0x05};
  const std::vector<std::uint8_t> bad_ring = {0x70, 0x00, 0x00, 0x05};
  bytes.insert(bytes.end(), bad_ring.begin(), bad_ring.end());
  prefix.insert(prefix.end(), bytes.begin(), bytes.end());
  const fs::path dir = test::fresh_dir("ecat_parts");
  const std::size_t cut = 4 * (prefix.size() / 8);
  write_bytes(dir / "run_1.lm", {prefix.begin(), prefix.begin() + static_cast<long>(cut)});
  write_bytes(dir / "run_2.lm", {prefix.begin() + static_cast<long>(cut), prefix.end()});
  CHECK(io::ecat_parts(dir / "run_1.lm").size() == 2);
  auto reader = io::open_lors({dir / "run_1.lm"});
  CHECK(reader->info().paths.size() == 2);
  LorBatch out, chunk;
  while (reader->next(chunk, 100)) out.append(chunk);
  CHECK(out.size() == 900);
  const io::ReadCounters c = reader->counters();
  CHECK(c.at("events: random (delayed)") == 100);
  CHECK(c.at("events: before the first time mark") == 1);
  CHECK(c.at("events: ring out of range") == 1);

  io::ReadOptions keep;
  keep.ecat.keep_randoms = true;
  CHECK(io::read_all_lors({dir / "run_1.lm"}, keep).size() == 1000);
}

TEST_CASE("bad HR++ files are errors naming the part and byte", "[io][ecat]") {
  const fs::path dir = test::fresh_dir("ecat_bad");
  auto error_of = [&](const std::vector<std::uint8_t>& bytes) {
    try {
      io::read_all_lors({write_bytes(dir / "bad_1.lm", bytes)});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK_THAT(error_of({0x80, 0, 0, 9, 0, 0, 0, 5, 0x80}),
             Catch::Contains("bad_1.lm: byte 8") && Catch::Contains("partial record"));
  CHECK_THAT(error_of({0x80, 0, 0, 9, 0x80, 0, 0, 3}),
             Catch::Contains("byte 4") && Catch::Contains("time mark 3 ms after 9 ms"));
  io::ReadOptions ro;
  ro.ecat.ring_radius_mm = -1;
  CHECK_THROWS_AS(io::read_all_lors({dir / "bad_1.lm"}, ro), OptionError);
}
