// The bits of a modular-camera data word, shared by the reader and the encoder.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "peptflow/io/modular_options.hpp"

namespace peptflow::io::modular {

constexpr std::size_t kHeaderBytes = 1000;
constexpr std::uint32_t kMarker = 0xFACEFACEu;

inline std::uint32_t reverse16(std::uint32_t x) {
  std::uint32_t r = 0;
  for (int i = 0; i < 16; ++i) r |= ((x >> i) & 1u) << (15 - i);
  return r;
}

struct Word {
  std::uint32_t tag, module_pair, board, block_a, block_b, segment_a, segment_b, plane_a, plane_b;
};

inline Word decode(std::uint32_t w) {
  const std::uint32_t w1 = reverse16(w & 0xFFFFu), w2 = reverse16(w >> 16);
  Word d{};
  d.tag = w2 & 0xFu;
  d.module_pair = w1 & 0x3Fu;
  d.block_a = (w2 >> 7) & 3u;
  d.block_b = (w2 >> 13) & 3u;
  d.segment_a = (w2 >> 10) & 7u;
  d.segment_b = (w2 >> 4) & 7u;
  d.plane_a = (w1 >> 8) & 3u;
  d.plane_b = (w1 >> 11) & 3u;
  const std::uint32_t board = (w1 >> 14) & 3u;
  d.board = (board == 1 || board == 2) ? 3 - board : board;  // boards 1 and 2 are swapped
  return d;
}

/// Inverse of decode (fields must be in range; the unused bits are 0).
inline std::uint32_t encode(const Word& d) {
  const std::uint32_t board = (d.board == 1 || d.board == 2) ? 3 - d.board : d.board;
  const std::uint32_t w1 = d.module_pair | (d.plane_a << 8) | (d.plane_b << 11) | (board << 14);
  const std::uint32_t w2 =
      d.tag | (d.segment_b << 4) | (d.block_a << 7) | (d.segment_a << 10) | (d.block_b << 13);
  return reverse16(w1) | (reverse16(w2) << 16);
}

/// The crystal (block, segment, plane) of a placed bucket.
inline std::array<double, 3> place(const ModularBucket& b, std::uint32_t block,
                                   std::uint32_t segment, std::uint32_t plane,
                                   const ModularOptions& o) {
  const double u =
      o.block_pitch_mm * (2.0 - block) + o.u_offset_mm - o.segment_width_mm * (7.0 - segment);
  const double v = o.plane_height_mm * plane;
  return {b.origin[0] + u * b.u_axis[0] + v * b.v_axis[0],
          b.origin[1] + u * b.u_axis[1] + v * b.v_axis[1],
          b.origin[2] + u * b.u_axis[2] + v * b.v_axis[2]};
}

}  // namespace peptflow::io::modular
