// peptflow/sim/random.hpp - a small, fast, reproducible random number generator.
//
// Why not <random>: the standard engines are reproducible but the standard distributions
// (std::normal_distribution, ...) are not specified bit for bit and differ between library
// implementations, and some cache state between calls. The simulator promises "same seed,
// same bytes" on every platform, so it uses this generator and its own samplers.
//
// Rng is xoshiro256** (Blackman & Vigna 2018; period 2^256 - 1, passes BigCrush) whose
// 256-bit state is derived from (seed, stream) by the SplitMix64 mixer. Different streams
// of one seed are statistically independent for all practical purposes: the simulator
// gives every time slice its own stream, so slices can be generated in any order (or in
// parallel) and give the same numbers.
//
// Thread safety: an Rng is a plain value; use one per thread.
#pragma once

#include <cmath>
#include <cstdint>

namespace peptflow::sim {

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
    for (int i = 0; i < 4; ++i)
      s_[i] = mix64(key + static_cast<std::uint64_t>(i + 1) * golden);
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

  /// Exponential with mean 1.
  double exponential() noexcept { return -std::log(uniform_positive()); }

  /// Standard normal (mean 0, sd 1) by Marsaglia's polar method. The method makes two
  /// values at a time; the second is kept for the next call (part of this Rng's state, so
  /// the sequence is still fully determined by (seed, stream)).
  double normal() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * m;
    has_spare_ = true;
    return u * m;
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
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace peptflow::sim
