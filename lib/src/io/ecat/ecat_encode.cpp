// encode_ecat: LoRs on the HR++ ring -> 966 list-mode records, the reader's inverse, for
// tests (no real file exists to test against).
#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "peptflow/core/error.hpp"
#include "peptflow/io/ecat.hpp"

namespace peptflow::io {

namespace {

void put(std::vector<std::uint8_t>& out, std::uint32_t w) {
  out.push_back(static_cast<std::uint8_t>(w >> 24));
  out.push_back(static_cast<std::uint8_t>(w >> 16));
  out.push_back(static_cast<std::uint8_t>(w >> 8));
  out.push_back(static_cast<std::uint8_t>(w));
}

/// Nearest detector and ring of an endpoint; throws naming the row if outside the rings.
std::pair<std::int64_t, std::int64_t> snap(double x, double y, double z, const EcatOptions& o,
                                           std::size_t row) {
  const auto n = static_cast<std::int64_t>(o.detectors_per_ring);
  const double phi = std::atan2(y, x) - o.rotation_deg * std::numbers::pi / 180.0;
  auto d = static_cast<std::int64_t>(
      std::llround(phi * static_cast<double>(n) / (2.0 * std::numbers::pi)));
  d = ((d % n) + n) % n;
  const double k = z / o.ring_spacing_mm + (o.rings - 1) / 2.0;
  const auto ring = static_cast<std::int64_t>(std::llround(k));
  if (!std::isfinite(k) || ring < 0 || ring >= static_cast<std::int64_t>(o.rings))
    throw Error(
        fmt::format("encode_ecat: row {}: z = {} mm is outside the {} rings", row, z, o.rings));
  return {d, ring};
}

}  // namespace

std::vector<std::uint8_t> encode_ecat(const LorBatch& lors, const EcatOptions& o,
                                      const std::vector<bool>& randoms) {
  o.validate();
  if (!randoms.empty() && randoms.size() != lors.size())
    throw Error("encode_ecat: one random flag per LoR, or none");
  const auto n = static_cast<std::int64_t>(o.detectors_per_ring);
  std::vector<std::uint8_t> out;
  out.reserve(4 * (lors.size() + 16));
  std::int64_t ms = -1;
  for (std::size_t i = 0; i < lors.size(); ++i) {
    const double t = lors(i, LorBatch::t);
    if (!(t >= 0) || t >= double(1u << 27))
      throw Error(fmt::format("encode_ecat: row {}: t = {} ms is outside 0..2^27 ms", i, t));
    const auto now = static_cast<std::int64_t>(std::floor(t));
    if (now < ms) throw Error(fmt::format("encode_ecat: row {}: time runs backwards", i));
    if (ms < 0) ms = now - 1;
    while (ms < now) put(out, 0x80000000u | static_cast<std::uint32_t>(++ms));
    auto [d1, r1] = snap(lors(i, LorBatch::x1), lors(i, LorBatch::y1), lors(i, LorBatch::z1), o, i);
    auto [d2, r2] = snap(lors(i, LorBatch::x2), lors(i, LorBatch::y2), lors(i, LorBatch::z2), o, i);
    // Inverse of det1 = view + (tang >> 1), det2 = view - ((tang + 1) >> 1) + N/2 (mod N):
    // tang = det1 - det2 + N/2 (mod N, centred), view = det1 - (tang >> 1); a view in the
    // second half of the ring is the same line with the endpoints swapped.
    std::int64_t tang = 0, view = 0;
    for (int pass = 0; pass < 2; ++pass) {
      tang = ((d1 - d2 + n / 2) % n + n) % n;
      if (tang >= n / 2) tang -= n;
      view = ((d1 - (tang >> 1)) % n + n) % n;
      if (view < n / 2) break;
      std::swap(d1, d2);
      std::swap(r1, r2);
    }
    if (2 * tang >= std::int64_t{o.bins} || -2 * tang > std::int64_t{o.bins})
      throw Error(fmt::format("encode_ecat: row {}: the line is outside the {} bins", i, o.bins));
    const auto bin = static_cast<std::uint32_t>(tang >= 0 ? tang : tang + 512);
    const auto ra = static_cast<std::uint32_t>(r1), rb = static_cast<std::uint32_t>(r2);
    const std::uint32_t random = (!randoms.empty() && randoms[i]) ? 1u : 0u;
    put(out, static_cast<std::uint32_t>(view) | (bin << 9) | (random << 18) | ((ra % 8) << 19) |
                 ((rb % 8) << 22) | ((ra / 8) << 25) | ((rb / 8) << 28));
  }
  return out;
}

}  // namespace peptflow::io
