// encode_modular: events -> the bytes of a modular-camera file, the reader's inverse, for
// tests (no real file exists to test against).
#include <fmt/format.h>

#include "modular_layout.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/modular.hpp"

namespace peptflow::io {

namespace {

void put(std::vector<std::uint8_t>& out, std::uint32_t w) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(w >> (8 * i)));
}

void check(const ModularEvent& e, std::size_t i) {
  auto bad = [&](const char* what) {
    return Error(fmt::format("encode_modular: event {}: {}", i, what));
  };
  if (e.module_pair > 63) throw bad("module pair above 63 (6 bits)");
  if (e.board > 3 || e.block_a > 3 || e.block_b > 3 || e.plane_a > 3 || e.plane_b > 3)
    throw bad("board, block or plane above 3");
  if (e.segment_a > 7 || e.segment_b > 7) throw bad("segment above 7");
  if (e.tick % 2 != 0) throw bad("odd tick (the clock advances by 2 ticks per tag step)");
}

}  // namespace

std::vector<std::uint8_t> encode_modular(const std::vector<ModularEvent>& events,
                                         const std::string& header_text,
                                         std::size_t words_per_buffer) {
  if (header_text.size() > modular::kHeaderBytes)
    throw Error("encode_modular: the header text is longer than 1000 bytes");
  if (words_per_buffer == 0) throw Error("encode_modular: words_per_buffer must be >= 1");
  std::vector<std::uint8_t> out(header_text.begin(), header_text.end());
  out.resize(modular::kHeaderBytes, 0);
  out.reserve(out.size() + 4 * (events.size() + 3 * (events.size() / words_per_buffer + 1)));
  std::size_t in_buffer = words_per_buffer;  // a marker first
  auto emit = [&](std::uint32_t w) {
    if (in_buffer == words_per_buffer) {
      put(out, modular::kMarker), put(out, 0), put(out, 0);
      in_buffer = 0;
    }
    put(out, w);
    ++in_buffer;
  };
  std::uint64_t tick = events.empty() ? 0 : events.front().tick;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const ModularEvent& e = events[i];
    check(e, i);
    if (e.tick < tick) throw Error(fmt::format("encode_modular: event {}: tick runs backwards", i));
    while (e.tick - tick > 30) {  // filler: module pair 0, 30 ticks on
      tick += 30;
      emit(modular::encode({static_cast<std::uint32_t>(tick / 2) & 0xFu, 0, 0, 0, 0, 0, 0, 0, 0}));
    }
    tick = e.tick;
    emit(modular::encode({static_cast<std::uint32_t>(tick / 2) & 0xFu, e.module_pair, e.board,
                          e.block_a, e.block_b, e.segment_a, e.segment_b, e.plane_a, e.plane_b}));
  }
  return out;
}

}  // namespace peptflow::io
