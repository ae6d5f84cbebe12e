// peptflow/sim/random.hpp - a small, fast, reproducible random number generator.
//
// Why not <random>: the standard engines are reproducible but the standard distributions
// (std::normal_distribution, ...) are not specified bit for bit and differ between library
// implementations, and some cache state between calls. The simulator promises "same seed,
// same bytes", so it uses this generator and its own samplers.
//
// Rng is xoshiro256** (Blackman & Vigna 2018; period 2^256 - 1, passes BigCrush) whose
// 256-bit state is derived from (seed, stream) by the SplitMix64 mixer. Different streams
// of one seed are statistically independent for all practical purposes: the simulator
// gives every time slice its own stream, so slices can be generated in any order (or in
// parallel) and give the same numbers.
//
// Normal and exponential variates use the ziggurat method (Marsaglia & Tsang 2000) with
// 256 layers: one 64-bit draw and a comparison for about 99 % of the variates, so the
// detector blur costs little. The layer tables are computed once (an immutable table,
// not mutable global state). Bit-for-bit reproducibility holds for a given standard math
// library (the tables and the rare tail draws use exp and log).
//
// Thread safety: an Rng is a plain value; use one per thread.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace peptflow::sim {

namespace detail {

/// Ziggurat layer tables for a decreasing density f on [0, inf): x[0] = v / f(r) (the
/// base layer with its tail, as a virtual rectangle), x[1] = r, ..., x[256] = 0, and
/// f[i] = f(x[i]). Each layer has area v.
struct ZigguratTables {
  std::array<double, 257> x;
  std::array<double, 257> f;
};

inline ZigguratTables make_ziggurat(bool normal) {
  // r and v for 256 layers (Marsaglia & Tsang 2000).
  const double r = normal ? 3.6541528853610088 : 7.69711747013104972;
  const double v = normal ? 0.00492867323399 : 0.0039496598225815571993;
  auto f = [normal](double x) { return normal ? std::exp(-0.5 * x * x) : std::exp(-x); };
  auto f_inverse = [normal](double y) {
    return normal ? std::sqrt(-2.0 * std::log(y)) : -std::log(y);
  };
  ZigguratTables t{};
  t.x[0] = v / f(r);
  t.x[1] = r;
  for (int i = 1; i < 255; ++i) t.x[i + 1] = f_inverse(v / t.x[i] + f(t.x[i]));
  t.x[256] = 0.0;
  for (int i = 0; i < 257; ++i) t.f[i] = f(t.x[i]);
  return t;
}

inline const ZigguratTables& normal_tables() {
  static const ZigguratTables tables = make_ziggurat(true);
  return tables;
}
inline const ZigguratTables& exponential_tables() {
  static const ZigguratTables tables = make_ziggurat(false);
  return tables;
}

}  // namespace detail

/// SplitMix64 finaliser: a bijective 64-bit mixer (Steele, Lea & Flood 2014).
constexpr std::uint64_t mix64(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// xoshiro256** seeded from (seed, stream), with uniform, normal and exponential samplers
/// defined bit for bit here (so results do not depend on the standard library).
class Rng {
 public:
  /// The generator for stream `stream` of seed `seed`.
  explicit Rng(std::uint64_t seed = 0, std::uint64_t stream = 0) noexcept {
    constexpr std::uint64_t golden = 0x9E3779B97F4A7C15ULL;
    const std::uint64_t key = mix64(seed + golden) ^ mix64((stream + 1) * 0xD1B54A32D192ED03ULL);
    for (int i = 0; i < 4; ++i) s_[i] = mix64(key + static_cast<std::uint64_t>(i + 1) * golden);
    if ((s_[0] | s_[1] | s_[2] | s_[3]) == 0) s_[0] = golden;  // the one forbidden state
  }

  /// The next 64 random bits.
  std::uint64_t next_u64() noexcept {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform on [0, 1), 53 random bits.
  double uniform() noexcept { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

  /// Uniform on (0, 1]: safe to take the logarithm of.
  double uniform_positive() noexcept {
    return static_cast<double>((next_u64() >> 11) + 1) * 0x1.0p-53;
  }

  /// Exponential with mean 1 (ziggurat; the tail beyond r by memorylessness).
  double exponential() noexcept {
    const detail::ZigguratTables& z = detail::exponential_tables();
    double offset = 0.0;
    for (;;) {
      const std::uint64_t bits = next_u64();
      const unsigned i = static_cast<unsigned>(bits & 0xFF);
      const double x = static_cast<double>(bits >> 11) * 0x1.0p-53 * z.x[i];
      if (x < z.x[i + 1]) return offset + x;  // inside the layer's core rectangle
      if (i == 0) {                           // the tail beyond r is r + Exp(1)
        offset += z.x[1];
        continue;
      }
      if (z.f[i] + uniform() * (z.f[i + 1] - z.f[i]) < std::exp(-x)) return offset + x;
    }
  }

  /// Standard normal (mean 0, sd 1) by the ziggurat (Marsaglia's tail method beyond r).
  double normal() noexcept {
    const detail::ZigguratTables& z = detail::normal_tables();
    for (;;) {
      const std::uint64_t bits = next_u64();
      const unsigned i = static_cast<unsigned>(bits & 0xFF);
      const double sign = (bits & 0x100) ? -1.0 : 1.0;
      const double x = static_cast<double>(bits >> 11) * 0x1.0p-53 * z.x[i];
      if (x < z.x[i + 1]) return sign * x;
      if (i == 0) {
        const double r = z.x[1];
        double a, b;
        do {
          a = -std::log(uniform_positive()) / r;
          b = -std::log(uniform_positive());
        } while (b + b < a * a);
        return sign * (r + a);
      }
      if (z.f[i] + uniform() * (z.f[i + 1] - z.f[i]) < std::exp(-0.5 * x * x)) return sign * x;
    }
  }

  /// A uniformly distributed point on the unit circle, as (cos phi, sin phi), without
  /// trigonometric functions (rejection from the square, acceptance pi/4).
  void unit_circle(double& c, double& s) noexcept {
    double u, v, q;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      q = u * u + v * v;
    } while (q >= 1.0 || q < 1e-12);
    c = (u * u - v * v) / q;
    s = 2.0 * u * v / q;
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept {
    return (x << k) | (x >> (64 - k));
  }
  std::uint64_t s_[4];
};

}  // namespace peptflow::sim
