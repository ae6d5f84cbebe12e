// tests/robustness/hostile_read_test.cpp - inputs that once were read wrongly (issue 19):
// they are now read right, or refused with a message quoting at most a short excerpt.
// (Beside hostile_input_test.cpp, whose replacement operator new must stay alone in its file.)
#include <catch2/catch.hpp>
#include <string>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/text.hpp"
#include "robustness/hostile_rows.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;

namespace {
using test::kBirminghamHeader;
using test::kCsvHeader;
using test::kCsvRow;
std::string rows(int n, double t0 = 0.0) { return test::birmingham_rows(n, t0); }
}  // namespace

// ---- round two (issue 19): inputs that are read, but once were read wrongly -------------

TEST_CASE("hostile inputs: a magnitude below the smallest double is 0, a leading '+' is fine",
          "[robustness]") {
  const fs::path path = test::fresh_dir("hostile_numbers") / "tiny.txt";
  test::write_file(
      path, std::string(kBirminghamHeader) + "1e-400\t+190\t168.7\t1e-400\t142.8\n" + rows(1, 1.0));
  auto r = io::open_birmingham(path);
  LorBatch b;
  REQUIRE(r->next(b, 10));
  REQUIRE(b.size() == 2);
  CHECK(b(0, LorBatch::t) == 0.0);
  CHECK(b(0, LorBatch::x1) == 190.0);
  CHECK(b(0, LorBatch::x2) == 0.0);
}

TEST_CASE("hostile inputs: a UTF-8 byte-order mark is skipped, not part of the first column",
          "[robustness]") {
  const fs::path path = test::fresh_dir("hostile_bom") / "bom.csv";
  test::write_file(path, std::string("\xEF\xBB\xBF") + kCsvHeader + kCsvRow);
  const LorBatch b = io::read_all_lors({path});
  REQUIRE(b.size() == 1);
  CHECK(b(0, LorBatch::t) == 0.5);
  CHECK(b(0, LorBatch::z2) == 600.0);
}

TEST_CASE("hostile inputs: a last row cut inside its last number is counted as truncated",
          "[robustness]") {
  const fs::path dir = test::fresh_dir("hostile_cut");
  // "600" cut to "60": every field still parses, but there is no line break after it.
  test::write_file(dir / "cut.csv", std::string(kCsvHeader) + kCsvRow + "0.6,1,2,0,4,5,60");
  test::write_file(dir / "cut.txt", std::string(kBirminghamHeader) + rows(2) + "0.3\t190\t1\t2\t3");
  for (const char* name : {"cut.csv", "cut.txt"}) {
    INFO(name);
    auto r = io::open_lors({dir / name});
    LorBatch b;
    std::size_t n = 0;
    while (r->next(b, 100)) n += b.size();
    CHECK(n == (std::string(name) == "cut.csv" ? 1u : 2u));
    const io::ReadCounters counters = r->counters();
    const auto it = counters.find("rows: truncated last row dropped");
    REQUIRE(it != counters.end());
    CHECK(it->second == 1);
  }
}

TEST_CASE("hostile inputs: a message quotes at most a short escaped excerpt of a file",
          "[robustness]") {
  const fs::path path = test::fresh_dir("hostile_excerpt") / "notes.csv";
  // A foreign file whose first line is long and holds terminal escapes.
  test::write_file(path, "\x1b]0;owned\x07" + std::string(100000, 'p') + "\n1,2\n");
  std::string m;
  try {
    (void)io::read_all_lors({path});
  } catch (const Error& e) {
    m = e.what();
  }
  CHECK_THAT(m, Catch::Contains("\\x1b]0;owned\\x07"));
  CHECK(m.find('\x1b') == std::string::npos);
  CHECK(m.size() < path.string().size() + 200);
}
