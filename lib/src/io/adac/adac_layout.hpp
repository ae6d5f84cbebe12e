// adac_layout.hpp - the ADAC Forte list-mode layout as data (private to src/io/adac).
//
// The one place where the layout's constants and the coordinate bit table live. The reader
// (adac.cpp) and the encoder (adac_encode.cpp) each implement their direction from this
// table on their own; the tests check both against words computed by hand from the spec.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace peptflow::io::adac {

/// Word that starts every buffer; the next word is the CPU time (ms).
inline constexpr std::uint32_t kBufferMarker = 0xFACEFACEu;
/// Bytes of header before the first buffer marker: int32 separation, int32 gantry angle,
/// 1000 bytes of text.
inline constexpr std::size_t kTextOffset = 8;
inline constexpr std::size_t kTextBytes = 1000;
inline constexpr std::size_t kFirstMarkerOffset = 1008;
/// Smallest valid file: the header and the first buffer's marker and CPU time.
inline constexpr std::size_t kHeaderBytes = 1016;
/// Largest head separation accepted from a header (mm); more is not a camera.
inline constexpr std::int32_t kMaxSeparationMm = 10000;

/// mm per unit of the 10-bit coordinate value.
inline constexpr double kMmPerUnit = 0.59;
/// Head B's y runs the other way: y2 = kMmPerUnit * (kHeadBYFlip - v).
inline constexpr std::uint32_t kHeadBYFlip = 1024;
/// Tick increments of this many or more are glitches: ignored.
inline constexpr std::uint32_t kGlitchTicks = 130;

/// Flag bits of a data word.
inline constexpr unsigned kNotXBit = 7;    ///< 0: the word carries an X coordinate
inline constexpr unsigned kNotYBit = 9;    ///< 0: the word carries a Y coordinate
inline constexpr unsigned kPairBit = 22;   ///< 1: the event's second X word
inline constexpr unsigned kHeadABit = 23;  ///< 1: head A, 0: head B
inline constexpr unsigned kTagShift = 24;  ///< bits 31-24: the 8-bit time tag

/// Bit k of the 10-bit coordinate value is the INVERSE of word bit kValueBit[k].
inline constexpr std::array<unsigned, 10> kValueBit{13, 11, 18, 19, 21, 16, 14, 12, 10, 8};

/// Bits the layout leaves unused (0-4, 6) or that hold dropped low-order bits of the 14-bit
/// value (15, 17, 20); bit 22 is also a dropped bit, but it is the pair flag of X words.
/// Bit 5 is not described by the layout: it is ignored and written as 0.
inline constexpr std::uint32_t kIgnoredBits =
    0x1Fu | (1u << 6) | (1u << 15) | (1u << 17) | (1u << 20);

/// The 10-bit coordinate value of a data word (reader side, adac.cpp).
std::uint32_t decode_value(std::uint32_t word) noexcept;
/// The word bits that carry the 10-bit value `v` (encoder side, adac_encode.cpp); other
/// bits are 0. `v` must be < 1024.
std::uint32_t encode_value(std::uint32_t v) noexcept;

}  // namespace peptflow::io::adac
