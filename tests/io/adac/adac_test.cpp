// Tests of the ADAC Forte list-mode reader and encoder.
//
// Hand-built words are computed by hand from the layout table (formats/adac-forte.md):
// bit k of the 10-bit value v is the inverse of word bit b(k), b = 13 11 18 19 21 16 14 12 10 8.
// All ten value bits set (v = 0) is 0x002D7D00; flags: bit 7 = 0 X word, bit 9 = 0 Y word,
// bit 22 pair, bit 23 head A; bits 31-24 the time tag.
#include "peptflow/io/adac.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "io/adac/adac_layout.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace peptflow;
using namespace peptflow::io;

namespace {

constexpr std::uint32_t kMarker = 0xFACEFACEu;

/// Bytes of an ADAC file: header (separation, gantry 0, text) then `words` from byte 1008.
std::string adac_bytes(const std::vector<std::uint32_t>& words, std::int32_t separation = 600,
                       const std::string& text = "hand-built") {
  std::string b;
  auto put = [&b](std::uint32_t w) {
    for (int k = 0; k < 4; ++k) b.push_back(static_cast<char>((w >> (8 * k)) & 0xFFu));
  };
  put(static_cast<std::uint32_t>(separation));
  put(0);
  b += text;
  b.resize(1008, '\0');
  for (auto w : words) put(w);
  return b;
}

fs::path write_words(const fs::path& path, const std::vector<std::uint32_t>& words,
                     std::int32_t separation = 600) {
  test::write_file(path, adac_bytes(words, separation));
  return path;
}

void write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  test::write_file(path, std::string(bytes.begin(), bytes.end()));
}

LorBatch read_all(LorReader& reader, std::size_t chunk = 1 << 16) {
  LorBatch all, part;
  while (reader.next(part, chunk)) all.append(part);
  return all;
}

/// Expects `f` to throw an InputError at byte `offset` of `path` whose reason contains `what`.
template <class F>
void expect_byte_error(F&& f, const fs::path& path, std::uint64_t offset, const std::string& what) {
  try {
    f();
    FAIL("no InputError thrown");
  } catch (const InputError& e) {
    INFO(e.what());
    CHECK(e.path() == path.string());
    CHECK(e.where() == InputError::Where::byte);
    CHECK(e.position() == offset);
    CHECK(e.reason().find(what) != std::string::npos);
  }
}

/// Synthetic LoRs in the ADAC frame: Poisson-like gaps (mean 50 us) with occasional gaps of
/// several ms (which need filler words), coordinates uniform over the heads.
LorBatch synthetic_lors(std::size_t n, double separation, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::exponential_distribution<double> gap(1.0 / 0.05);  // ms
  std::uniform_real_distribution<double> coord(0.0, 603.0), coord_y2(1.0, 603.0), u(0.0, 1.0);
  LorBatch lors;
  double t = 0.3;
  for (std::size_t i = 0; i < n; ++i) {
    if (u(rng) >= 0.01) t += gap(rng);  // else the same time as the previous LoR
    if (u(rng) < 0.002) t += 5.0 * u(rng);
    lors.push_back({t, coord(rng), coord(rng), 0.0, coord(rng), coord_y2(rng), separation});
  }
  return lors;
}

}  // namespace

TEST_CASE("ADAC coordinate bits decode and encode as computed by hand from the table",
          "[io][adac]") {
  using adac::decode_value;
  using adac::encode_value;
  // v = 0: every value bit stored as 1.
  CHECK(encode_value(0) == 0x002D7D00u);
  // v = 1: k = 0 -> word bit 13 cleared.
  CHECK(encode_value(1) == 0x002D5D00u);
  // v = 5 = k0 + k2 -> bits 13 and 18 cleared.
  CHECK(encode_value(5) == 0x00295D00u);
  // v = 512: k = 9 -> bit 8 cleared.
  CHECK(encode_value(512) == 0x002D7C00u);
  // v = 682 = 0b1010101010: k1,3,5,7,9 -> bits 11, 19, 16, 12, 8 cleared; left 10,13,14,18,21.
  CHECK(encode_value(682) == 0x00246400u);
  // v = 1023: every value bit stored as 0.
  CHECK(encode_value(1023) == 0u);

  // Whole words, head A: X first word v = 0 (tag 0x12); X v = 1 (tag 0xFF); Y v = 1023.
  CHECK(decode_value(0x12AD7F00u) == 0);
  CHECK(decode_value(0xFFAD5F00u) == 1);
  CHECK(decode_value(0x00800080u) == 1023);
  CHECK(decode_value(0x10A46600u) == 682);
  // Head B: X pair word v = 512 (tag 0x34); Y v = 5 (tag 0x01); Y v = 682 (tag 0x80).
  CHECK(decode_value(0x346D7E00u) == 512);
  CHECK(decode_value(0x01295D80u) == 5);
  CHECK(decode_value(0x80246480u) == 682);
  // The unused (0-4, 6) and dropped (15, 17, 20) bits do not change the value.
  CHECK(adac::kIgnoredBits == 0x0012805Fu);
  CHECK(decode_value(0x80246480u | 0x0012805Fu) == 682);
  CHECK(decode_value(0x00800080u | 0x0012805Fu) == 1023);
  // Every value survives encode -> decode.
  for (std::uint32_t v = 0; v < 1024; ++v) REQUIRE(decode_value(encode_value(v)) == v);
}

TEST_CASE("ADAC hand-built recording decodes to hand-computed LoRs", "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_hand");
  // Buffer 1 at CPU 100 ms (ticks 0). Event 1, tag 0x10 -> 0x14: head A X first v = 682,
  // head A Y v = 1023, head B X pair v = 512, head B Y v = 682: completes at tick 4.
  // Buffer 2 at CPU 102 ms with 4 ticks: 2 ticks per ms. Event 2, tag 0x1C (tick 12): head B
  // X first v = 1, head B Y v = 5, head A X pair v = 0, head A Y v = 1 -> t = 6 ms.
  const fs::path path = write_words(dir / "hand.da01",
                                    {kMarker, 100,              //
                                     0x10A46600u, 0x10800080u,  //
                                     0x146D7E00u, 0x14246480u,  //
                                     kMarker, 102,              //
                                     0x1C2D5F00u, 0x1C295D80u,  //
                                     0x1CED7F00u, 0x1CAD5D80u},
                                    450);
  auto reader = open_adac({path});
  const SourceInfo& info = reader->info();
  CHECK(info.format == Format::adac);
  CHECK(info.kind == DataKind::lors);
  REQUIRE(info.separation_mm);
  CHECK(*info.separation_mm == 450.0);
  CHECK(info.header_text == "hand-built");
  CHECK(info.columns == std::vector<std::string>{"t", "x1", "y1", "z1", "x2", "y2", "z2"});
  CHECK(std::stod(info.attributes.at("adac_ticks_per_ms")) == Approx(2.0).epsilon(1e-12));
  const LorBatch lors = read_all(*reader);
  REQUIRE(lors.size() == 2);
  const double e = 1e-9;
  CHECK(lors(0, 0) == Approx(2.0).margin(e));
  CHECK(lors(0, 1) == Approx(0.59 * 682).margin(e));   // 402.38
  CHECK(lors(0, 2) == Approx(0.59 * 1023).margin(e));  // 603.57
  CHECK(lors(0, 3) == 0.0);
  CHECK(lors(0, 4) == Approx(0.59 * 512).margin(e));  // 302.08
  CHECK(lors(0, 5) == Approx(0.59 * 342).margin(e));  // head B: 0.59 (1024 - 682) = 201.78
  CHECK(lors(0, 6) == 450.0);
  CHECK(lors(1, 0) == Approx(6.0).margin(e));
  CHECK(lors(1, 1) == Approx(0.0).margin(e));
  CHECK(lors(1, 2) == Approx(0.59).margin(e));
  CHECK(lors(1, 4) == Approx(0.59).margin(e));
  CHECK(lors(1, 5) == Approx(0.59 * 1019).margin(e));  // 601.21
  const ReadCounters c = reader->counters();
  CHECK(c.at("buffers") == 2);
  CHECK(c.at("words: data") == 8);
  CHECK(c.at("words: in LoRs") == 8);
  CHECK(c.at("words: neither X nor Y") == 0);
}

TEST_CASE("ADAC glitch increments are counted and do not advance time or make LoRs", "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_glitch");
  // Buffer at CPU 0 (tick 0). Event 1 at tag 10 (tick 0); a filler (bits 7 and 9 set) at
  // tag 15 (tick 5); buffer at CPU 5: the two buffers fix 1 tick per ms before any glitch.
  // Then a filler at tag 9: increment (9 - 15) mod 256 = 250 >= 130, a glitch, ignored.
  // Event 2 at tag 20: increment from the glitch word's tag, 20 - 9 = 11 -> tick 16.
  // Event 3: its last word (head B Y) has tag 20 + 130 = 150: a glitch, ignored: tick 16.
  const fs::path path = write_words(dir / "g.da01", {kMarker, 0,                //
                                                     0x0AA46600u, 0x0A800080u,  //
                                                     0x0A6D7E00u, 0x0A246480u,  //
                                                     0x0F000280u,               //
                                                     kMarker, 5,                //
                                                     0x09000280u,               //
                                                     0x142D5F00u, 0x14295D80u,  //
                                                     0x14ED7F00u, 0x14AD5D80u,  //
                                                     0x14A46600u, 0x14800080u,  //
                                                     0x146D7E00u, 0x96246480u});
  auto reader = open_adac({path});
  const LorBatch lors = read_all(*reader);
  REQUIRE(lors.size() == 3);
  CHECK(lors(0, 0) == Approx(0.0).margin(1e-9));
  CHECK(lors(1, 0) == Approx(16.0).margin(1e-9));
  CHECK(lors(2, 0) == Approx(16.0).margin(1e-9));  // the glitch did not move it to 146
  const ReadCounters c = reader->counters();
  CHECK(c.at("words: glitch increments (time not advanced)") == 2);
  CHECK(c.at("words: neither X nor Y") == 2);
  CHECK(c.at("words: data") == 14);
  CHECK(c.at("words: in LoRs") == 12);
}

TEST_CASE("ADAC garbage words and broken events are counted, every word accounted for",
          "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_garbage");
  const std::vector<std::uint32_t> words = {
      kMarker,     0,
      0x0A800080u,               // Y word before any X word: dropped by the next first X
      0x0AA46600u,               // head A X first ...
      0x0A800080u,               // ... head A Y; then a new first X: both dropped
      0x0BFFFFFFu,               // bits 7 and 9 set: neither X nor Y
      0x0C2D5F00u, 0x0C295D80u,  // event: head B X first, head B Y,
      0x0C000380u,               // garbage (bits 7, 9 set)
      0x0CED7F00u, 0x0CAD5D80u,  // head A X pair, head A Y -> LoR at tick 2
      kMarker,     2,
      0x0D800080u,  // a Y word and a pair X word, never completed
      0x0D6D7E00u,
      0x0EA46600u,  // first X at the end of the recording: incomplete at end
  };
  const fs::path path = write_words(dir / "garbage.da01", words);
  auto reader = open_adac({path});
  const LorBatch lors = read_all(*reader);
  REQUIRE(lors.size() == 1);
  CHECK(lors(0, 0) == Approx(2.0).margin(1e-9));
  const ReadCounters c = reader->counters();
  CHECK(c.at("buffers") == 2);
  CHECK(c.at("words: data") == 12);
  CHECK(c.at("words: in LoRs") == 4);
  CHECK(c.at("words: neither X nor Y") == 2);
  CHECK(c.at("words: incomplete events dropped") == 5);  // 1 + 2 (before), 2 (Y + pair X)
  CHECK(c.at("words: incomplete event at end") == 1);
  CHECK(c.at("words: data") == c.at("words: in LoRs") + c.at("words: neither X nor Y") +
                                   c.at("words: incomplete events dropped") +
                                   c.at("words: incomplete event at end"));
  // (file words) = 2 per buffer + data words
  CHECK(2 * c.at("buffers") + c.at("words: data") == words.size());
}

TEST_CASE("ADAC encoder writes the layout: header, buffers, hand-computed words", "[io][adac]") {
  AdacEncodeOptions o;
  o.separation_mm = 550;
  o.gantry_angle = 90;
  o.header_text = "peptflow test";
  o.first_tag = 0x20;
  o.start_cpu_ms = 5000;
  LorBatch one;
  // x1 = 0.59*682, y1 = 0.59*1023, x2 = 0.59*512, y2 = 0.59*(1024 - 5), at t = 0.
  one.push_back({0.0, 0.59 * 682, 0.59 * 1023, 0.0, 0.59 * 512, 0.59 * 1019, 550.0});
  const std::vector<std::uint8_t> b = encode_adac(one, o);
  auto word = [&b](std::size_t offset) {
    return static_cast<std::uint32_t>(b[offset]) |
           (static_cast<std::uint32_t>(b[offset + 1]) << 8) |
           (static_cast<std::uint32_t>(b[offset + 2]) << 16) |
           (static_cast<std::uint32_t>(b[offset + 3]) << 24);
  };
  REQUIRE(b.size() >= 1032);
  CHECK(b.size() % 4 == 0);
  CHECK(word(0) == 550u);
  CHECK(word(4) == 90u);
  CHECK(std::string(reinterpret_cast<const char*>(b.data()) + 8) == "peptflow test");
  CHECK(b[8 + 999] == 0);
  CHECK(word(1008) == kMarker);
  CHECK(word(1012) == 5000u);
  CHECK(word(1016) == 0x20A46600u);  // tag 0x20 | head A | not-Y | value 682
  CHECK(word(1020) == 0x20800080u);  // head A Y, v = 1023
  CHECK(word(1024) == 0x206D7E00u);  // head B X pair, v = 512
  CHECK(word(1028) == 0x20295D80u);  // head B Y, v = 5
  // Then fillers up to tick 1000 (1 ms at the default 1000 ticks/ms) and a second buffer at
  // CPU 5001, so that a reader can calibrate.
  CHECK(word(b.size() - 8) == kMarker);
  CHECK(word(b.size() - 4) == 5001u);
  // 1000 ticks in steps of at most 128: 8 fillers, the last one with tag (0x20 + 1000) % 256.
  CHECK(b.size() == 1032 + 8 * 4 + 8);
  CHECK(word(b.size() - 12) == ((((0x20u + 1000u) & 0xFFu) << 24) | 0x280u));
}

TEST_CASE("ADAC encode -> decode round trip of 20,000 LoRs is exact to the format's resolution",
          "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_roundtrip");
  const std::size_t n = 20000;
  auto tpm = GENERATE(0.0, 333.3, 1.0e4);
  const LorBatch in = synthetic_lors(n, 600.0, 42);
  AdacEncodeOptions o;
  o.separation_mm = 600;
  o.header_text = "synthetic";
  o.ticks_per_ms = tpm;
  o.words_per_buffer = 1000;
  o.start_cpu_ms = 123456;
  o.first_tag = 200;
  o.noise_seed = 7;
  const AdacEncoding enc = encode_adac_parts(in, o, 1);
  const fs::path path = dir / "rt.da01";
  write_bytes(path, enc.parts.front());
  auto reader = open_adac({path});
  const double ticks_per_ms = std::stod(reader->info().attributes.at("adac_ticks_per_ms"));
  // Buffers sit on whole CPU ms to within half a tick: the fit recovers the clock (exactly
  // for a whole number of ticks per ms; to ~1e-6 relative with a fractional one).
  CHECK(ticks_per_ms == Approx(enc.ticks_per_ms).epsilon(1e-5));
  const LorBatch out = read_all(*reader);
  REQUIRE(out.size() == n);
  const double half_unit = 0.59 / 2 + 1e-9;
  const double tick_ms = 1.0 / enc.ticks_per_ms;
  double worst_xy = 0, worst_t = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c : {1, 2, 4, 5})
      worst_xy = std::max(worst_xy, std::abs(out(i, c) - in(i, c)));
    worst_t = std::max(worst_t, std::abs(out(i, 0) - in(i, 0)));
    REQUIRE(out(i, 3) == 0.0);
    REQUIRE(out(i, 6) == 600.0);
    if (i > 0) REQUIRE(out(i, 0) >= out(i - 1, 0));
  }
  CHECK(worst_xy <= half_unit);
  CHECK(worst_xy > 0.2);  // the quantisation is really there (uniform inputs)
  CHECK(worst_t <= tick_ms);
  const ReadCounters c = reader->counters();
  CHECK(c.at("buffers") == enc.buffers);
  CHECK(c.at("buffers") > 20);
  CHECK(c.at("words: data") == enc.data_words);
  CHECK(c.at("words: in LoRs") == 4 * n);
  CHECK(c.at("words: neither X nor Y") == enc.filler_words);
  CHECK(c.at("words: glitch increments (time not advanced)") == 0);
  CHECK(c.at("words: incomplete events dropped") == 0);
  CHECK(c.at("words: incomplete event at end") == 0);
  CHECK(c.at("words: repeated coordinate in an event") == 0);
}

TEST_CASE("ADAC recording split over 3 parts reads as one, with continuous time", "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_parts");
  const LorBatch in = synthetic_lors(12000, 600.0, 3);
  AdacEncodeOptions o;
  o.words_per_buffer = 512;
  o.noise_seed = 11;
  const std::vector<fs::path> written = write_adac(dir / "run.da01", in, o, 3);
  REQUIRE(written.size() == 3);
  CHECK(written[1] == dir / "run.da02");
  CHECK(written[2] == dir / "run.da03");
  write_bytes(dir / "whole.da01", encode_adac(in, o));

  const std::vector<fs::path> parts = adac_parts(dir / "run.da01");
  REQUIRE(parts == written);
  auto split = open_adac(parts);
  CHECK(split->info().paths == written);
  const LorBatch from_parts = read_all(*split);
  auto whole_reader = open_adac({dir / "whole.da01"});
  const LorBatch from_whole = read_all(*whole_reader);
  CHECK(split->info().attributes.at("adac_ticks_per_ms") ==
        whole_reader->info().attributes.at("adac_ticks_per_ms"));
  REQUIRE(from_parts.size() == in.size());
  CHECK(from_parts == from_whole);
  CHECK(split->counters() == whole_reader->counters());
  for (std::size_t i = 0; i < in.size(); ++i)
    REQUIRE(std::abs(from_parts(i, 0) - in(i, 0)) <= 1.0 / 1000);

  // The generic entry point brings in the parts from x.da01 alone.
  const LorBatch via_dispatch = read_all_lors({dir / "run.da01"});
  CHECK(via_dispatch == from_whole);
}

TEST_CASE("ADAC chunked reads give the same rows for any chunk size", "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_chunks");
  const LorBatch in = synthetic_lors(3000, 600.0, 5);
  AdacEncodeOptions o;
  o.words_per_buffer = 300;
  write_adac(dir / "c.da01", in, o, 2);
  auto whole = open_adac(adac_parts(dir / "c.da01"));
  const LorBatch reference = read_all(*whole, std::numeric_limits<std::size_t>::max());
  REQUIRE(reference.size() == in.size());
  for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{1000}}) {
    INFO("chunk " << chunk);
    auto reader = open_adac(adac_parts(dir / "c.da01"));
    LorBatch all, part;
    while (reader->next(part, chunk)) {
      REQUIRE(!part.empty());
      REQUIRE(part.size() <= chunk);
      all.append(part);
    }
    CHECK(part.empty());
    CHECK(!reader->next(part, chunk));  // stays at the end
    CHECK(all == reference);
    CHECK(reader->counters() == whole->counters());
  }
}

TEST_CASE("ADAC probe reads the headers only; the text fills all 1000 bytes", "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_probe");
  LorBatch one;
  one.push_back({0.0, 10, 10, 0, 10, 10, 480});
  AdacEncodeOptions o;
  o.separation_mm = 480;
  o.gantry_angle = -3;
  o.header_text = std::string(999, 'a') + "z";  // no NUL: the text is exactly 1000 bytes
  write_adac(dir / "p.da01", one, o);
  const SourceInfo info = probe_adac({dir / "p.da01"});
  CHECK(info.format == Format::adac);
  CHECK(*info.separation_mm == 480.0);
  CHECK(info.header_text == o.header_text);
  CHECK(info.attributes.at("adac_gantry_angle") == "-3");
  CHECK(info.attributes.count("adac_ticks_per_ms") == 0);
  auto reader = open_adac({dir / "p.da01"});
  CHECK(reader->info().header_text == o.header_text);
  CHECK(reader->info().attributes.at("adac_gantry_angle") == "-3");
  const fs::path bad = write_words(dir / "bad.da01", {0x1u, 0}, 480);
  expect_byte_error([&] { probe_adac({bad}); }, bad, 1008, "0xFACEFACE");
}

TEST_CASE("ADAC parts: x.da01 brings the consecutive parts, anything else is alone", "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_partnames");
  for (const char* name :
       {"a.da01", "a.da02", "a.da03", "a.da05", "b.da02", "b.da03", "C.DA01", "C.DA02", "d.dat"})
    test::write_file(dir / name, "x");
  // a.da05 after a.da03: a.da04 is missing, said rather than silently dropping a.da05.
  CHECK_THROWS_WITH(adac_parts(dir / "a.da01"), Catch::Contains((dir / "a.da05").string()) &&
                                                    Catch::Contains("a.da04") &&
                                                    Catch::Contains("gap"));
  CHECK(adac_parts(dir / "b.da02") == std::vector<fs::path>{dir / "b.da02"});
  CHECK(adac_parts(dir / "C.DA01") == std::vector<fs::path>{dir / "C.DA01", dir / "C.DA02"});
  CHECK(adac_parts(dir / "d.dat") == std::vector<fs::path>{dir / "d.dat"});
  CHECK(adac_parts(dir / "missing.da01") == std::vector<fs::path>{dir / "missing.da01"});
}

TEST_CASE("ADAC parts named .daNN_MM join the chain in order, gaps are errors", "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_partnames_mm");
  for (const char* name :
       {"r.da01", "r.da01_01", "r.da01_02", "r.da02_01", "r.da02_02", "r.da03", "s.da01_01",
        "s.da01_03", "t.da01_00", "t.da01_01", "u.da01", "u.da02_02", "v.da01_02"})
    test::write_file(dir / name, "x");
  CHECK(adac_parts(dir / "r.da01") == std::vector<fs::path>{dir / "r.da01", dir / "r.da01_01",
                                                            dir / "r.da01_02", dir / "r.da02_01",
                                                            dir / "r.da02_02", dir / "r.da03"});
  CHECK(detect_format(dir / "r.da01_02") == Format::adac);
  CHECK_THROWS_WITH(adac_parts(dir / "s.da01_01"), Catch::Contains((dir / "s.da01_03").string()) &&
                                                       Catch::Contains("s.da01_02") &&
                                                       Catch::Contains("gap"));
  CHECK(adac_parts(dir / "t.da01_00") ==
        std::vector<fs::path>{dir / "t.da01_00", dir / "t.da01_01"});
  CHECK(adac_parts(dir / "t.da01_01") == std::vector<fs::path>{dir / "t.da01_01"});
  CHECK_THROWS_WITH(adac_parts(dir / "u.da01"),
                    Catch::Contains((dir / "u.da02_02").string()) && Catch::Contains("u.da02"));
  CHECK(adac_parts(dir / "v.da01_02") == std::vector<fs::path>{dir / "v.da01_02"});
}

TEST_CASE("ADAC bad files give InputError at the right byte", "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_errors");
  const std::vector<std::uint32_t> good = {
      kMarker, 0, 0x0AA46600u, 0x0A800080u, 0x0B6D7E00u, 0x0B246480u, kMarker, 1, 0x0C000280u};

  SECTION("shorter than the header") {
    const fs::path p = dir / "short.da01";
    test::write_file(p, adac_bytes({}).substr(0, 500));
    expect_byte_error([&] { open_adac({p}); }, p, 500, "shorter than the 1016-byte header");
    const fs::path q = dir / "short2.da01";
    test::write_file(q, adac_bytes({kMarker}));  // 1012 bytes: no CPU time
    expect_byte_error([&] { open_adac({q}); }, q, 1012, "shorter than");
  }
  SECTION("separation not positive or absurd") {
    for (std::int32_t sep : {0, -600, 10001, 2000000000}) {
      const fs::path p = write_words(dir / "sep.da01", good, sep);
      expect_byte_error([&] { open_adac({p}); }, p, 0, "head separation");
    }
  }
  SECTION("no buffer marker at byte 1008") {
    std::vector<std::uint32_t> w = good;
    w[0] = 0x12345678u;
    const fs::path p = write_words(dir / "nomarker.da01", w);
    expect_byte_error([&] { open_adac({p}); }, p, 1008, "0xFACEFACE");
  }
  SECTION("trailing partial word") {
    const fs::path p = dir / "partial.da01";
    test::write_file(p, adac_bytes(good) + std::string("\x01\x02\x03", 3));
    const std::uint64_t words_end = 1008 + 4 * good.size();
    expect_byte_error([&] { open_adac({p}); }, p, words_end, "trailing partial word of 3 bytes");
  }
  SECTION("CPU time running backwards") {
    std::vector<std::uint32_t> w = good;
    w[1] = 50;  // first buffer at 50 ms, second at 1 ms (word 7: byte 1008 + 28)
    const fs::path p = write_words(dir / "back.da01", w);
    expect_byte_error([&] { open_adac({p}); }, p, 1036, "before 50 ms");
  }
  SECTION("CPU time running backwards across parts") {
    const fs::path p1 = write_words(dir / "x.da01", good);  // buffers at 0 and 1 ms
    const fs::path p2 = write_words(dir / "x.da02", {kMarker, 0, 0x0D000280u});
    expect_byte_error([&] { open_adac(adac_parts(p1)); }, p2, 1012, "before 1 ms");
  }
  SECTION("separation differing between parts") {
    const fs::path p1 = write_words(dir / "y.da01", good, 600);
    const fs::path p2 = write_words(dir / "y.da02", {kMarker, 5, 0x0D000280u}, 601);
    expect_byte_error([&] { open_adac(adac_parts(p1)); }, p2, 0, "differs");
  }
  SECTION("buffer marker at the end without its CPU time") {
    std::vector<std::uint32_t> w = good;
    w.push_back(kMarker);
    const fs::path p = write_words(dir / "tail.da01", w);
    expect_byte_error([&] { open_adac({p}); }, p, 1008 + 4 * good.size(), "without a CPU time");
  }
}

TEST_CASE("ADAC clock calibration needs two buffers and a positive slope", "[io][adac]") {
  const fs::path dir = test::fresh_dir("adac_calibration");
  auto expect_calibration_error = [](const fs::path& p, const std::string& what) {
    try {
      open_adac({p});
      FAIL("no InputError thrown");
    } catch (const InputError& e) {
      INFO(e.what());
      CHECK(e.path() == p.string());
      CHECK(e.reason().find("cannot calibrate the clock") != std::string::npos);
      CHECK(e.reason().find(what) != std::string::npos);
    }
  };
  expect_calibration_error(write_words(dir / "one.da01", {kMarker, 0, 0x0AA46600u, 0x0A800080u,
                                                          0x0B6D7E00u, 0x0B246480u}),
                           "fewer than two buffers");
  expect_calibration_error(write_words(dir / "same.da01", {kMarker, 7, 0x0A000280u, 0x0B000280u,
                                                           kMarker, 7, 0x0C000280u}),
                           "same CPU time");
  // CPU time advances but no tick does: slope 0.
  expect_calibration_error(
      write_words(dir / "flat.da01", {kMarker, 0, 0x0A000280u, kMarker, 5, 0x0A000280u}),
      "not a positive number");
}

TEST_CASE("ADAC encoder rejects options and LoRs outside the layout", "[io][adac]") {
  LorBatch ok;
  ok.push_back({1.0, 10, 10, 0, 10, 10, 600});
  auto option_error = [&](AdacEncodeOptions o, const std::string& name) {
    try {
      encode_adac(ok, o);
      FAIL("no OptionError");
    } catch (const OptionError& e) {
      CHECK(e.option() == name);
    }
  };
  AdacEncodeOptions o;
  o.separation_mm = 600.5;
  option_error(o, "separation_mm");
  o = {};
  o.separation_mm = 0;
  option_error(o, "separation_mm");
  o = {};
  o.header_text = std::string(1001, 'a');
  option_error(o, "header_text");
  o = {};
  o.ticks_per_ms = 0.5;
  option_error(o, "ticks_per_ms");
  o = {};
  o.first_tag = 256;
  option_error(o, "first_tag");
  CHECK_THROWS_AS(encode_adac_parts(ok, {}, 0), OptionError);
  CHECK_THROWS_AS(encode_adac_parts(ok, {}, 50), Error);  // more parts than buffers

  auto row_error = [](const LorBatch& lors, const std::string& what) {
    try {
      encode_adac(lors, {});
      FAIL("no Error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find(what) != std::string::npos);
    }
  };
  LorBatch bad = ok;
  bad(0, 1) = 700;  // x1 beyond 1023 units
  row_error(bad, "row 0: x1");
  bad = ok;
  bad(0, 5) = 0.0;  // head B's y = 0 would need v = 1024
  row_error(bad, "row 0: y2");
  bad = ok;
  bad.push_back({0.5, 10, 10, 0, 10, 10, 600});
  row_error(bad, "row 1: t = 0.5 ms is before");
  bad = ok;
  bad(0, 6) = 610;
  row_error(bad, "z2");
  bad = ok;
  bad(0, 0) = std::nan("");
  row_error(bad, "row 0: t");
}
