#include <catch2/catch.hpp>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/text.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;

namespace {
fs::path sample(const char* name) { return test::data_dir() / "birmingham" / name; }

const char* kHeader =
    "Some free text\n"
    "\n"
    "describing the run.\n"
    "Separation=   600\n"
    "f(opt) :  0.050\n"
    " \n";

/// The InputError message of reading `text` as a Birmingham file, or "" if it reads.
std::string error_of(const std::string& name, const std::string& text) {
  const auto path = test::fresh_dir("birmingham_err_" + name) / name;
  test::write_file(path, text);
  try {
    io::read_all_lors({path}, {io::Format::birmingham});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("the real fluidised-bed recording reads whole", "[io][birmingham]") {
  auto reader = io::open_lors({sample("sample_1p_fluidised_bed.csv")});
  REQUIRE(reader->info().format == io::Format::birmingham);
  REQUIRE(reader->info().separation_mm);
  CHECK(*reader->info().separation_mm == 600.0);
  const LorBatch all = io::read_all_lors({sample("sample_1p_fluidised_bed.csv")});
  REQUIRE(all.size() == 80000);
  // First and last rows as the file has them; z from the face planes.
  CHECK(all(0, LorBatch::t) == 0.0);
  CHECK(all(0, LorBatch::x1) == 190.0);
  CHECK(all(0, LorBatch::y1) == 168.7);
  CHECK(all(0, LorBatch::z1) == 0.0);
  CHECK(all(0, LorBatch::x2) == 346.3);
  CHECK(all(0, LorBatch::y2) == 142.8);
  CHECK(all(0, LorBatch::z2) == 600.0);
  CHECK(all(79999, LorBatch::t) == 2644.4);
  CHECK(all(79999, LorBatch::y2) == 552.8);
}

TEST_CASE("the other real recordings: separation 712 mm, a truncated last row counted",
          "[io][birmingham]") {
  const LorBatch rot = io::read_all_lors({sample("sample_2p_42rpm.csv")});
  CHECK(rot.size() == 80000);
  CHECK(rot(79999, LorBatch::t) == 1666.0);
  CHECK(rot(0, LorBatch::z2) == 712.0);

  auto reader = io::open_lors({sample("sample_2p_static.csv")});
  LorBatch chunk;
  std::size_t rows = 0;
  double last = 0;
  while (reader->next(chunk, 4096)) {
    rows += chunk.size();
    last = chunk(chunk.size() - 1, LorBatch::t);
  }
  // The file ends with a stray "7": 30,026 complete rows, and the fragment is reported.
  CHECK(rows == 30026);
  CHECK(last == 728.0);
  CHECK(reader->counters().at("rows: truncated last row dropped") == 1);
}

TEST_CASE("a chunked read gives the same rows as a whole read, for any chunk size",
          "[io][birmingham]") {
  const auto path = sample("sample_2p_42rpm.csv");
  const LorBatch whole = io::read_all_lors({path});
  for (std::size_t chunk : {1u, 7u, 1000u, 65536u, 80000u, 1000000u}) {
    auto reader = io::open_lors({path});
    LorBatch part, joined;
    while (reader->next(part, chunk)) {
      REQUIRE(part.size() <= chunk);
      joined.append(part);
    }
    INFO("chunk " << chunk);
    CHECK(joined == whole);
  }
}

TEST_CASE("bad Birmingham files give one error naming the file and line", "[io][birmingham]") {
  const std::string rows = "  0.0\t1.0\t2.0\t3.0\t4.0\n  0.5\t1.0\t2.0\t3.0\t4.0\n";
  CHECK(error_of("ok.txt", kHeader + rows).empty());
  CHECK_THAT(
      error_of("nonnum.txt", std::string(kHeader) + rows + "1.0\t2.0\tabc\t3.0\t4.0\n"),
      Catch::Contains("nonnum.txt:9:") && Catch::Contains("column y1: 'abc' is not a number"));
  CHECK_THAT(error_of("nan.txt", std::string(kHeader) + rows + "1.0\tnan\t2.0\t3.0\t4.0\n"),
             Catch::Contains("nan.txt:9:") && Catch::Contains("non-finite"));
  CHECK_THAT(error_of("inf.txt", std::string(kHeader) + rows + "1.0\t1\t2.0\tinf\t4.0\n"),
             Catch::Contains("inf.txt:9:") && Catch::Contains("column x2: non-finite"));
  CHECK_THAT(error_of("back.txt", std::string(kHeader) + rows + "0.2\t1\t2\t3\t4\n"),
             Catch::Contains("back.txt:9:") && Catch::Contains("time runs backwards"));
  CHECK_THAT(error_of("fields.txt", std::string(kHeader) + "0.0\t1\t2\t3\n" + rows),
             Catch::Contains("fields.txt:7:") && Catch::Contains("expected 5 fields"));
  CHECK_THAT(error_of("extra.txt", std::string(kHeader) + rows + "1\t1\t2\t3\t4\t5\n"),
             Catch::Contains("extra.txt:9:") && Catch::Contains("found 6"));
  CHECK_THAT(error_of("nosep.txt", "free text\n\n" + rows),
             Catch::Contains("nosep.txt:3:") && Catch::Contains("Separation="));
  CHECK_THAT(error_of("absurd.txt", "Separation= 1e9\n\n" + rows),
             Catch::Contains("absurd.txt:1:") && Catch::Contains("separation"));
  CHECK_THAT(error_of("negative.txt", "Separation= -5\n\n" + rows),
             Catch::Contains("negative.txt:1:"));
  CHECK_THAT(
      error_of("header_only.txt", kHeader),
      Catch::Contains("header_only.txt: ") && Catch::Contains("not followed by any LoR rows"));
  CHECK_THAT(
      error_of("nul.txt", std::string(kHeader) + rows + std::string("1\t2\0\t3\t4\t5\n", 12)),
      Catch::Contains("nul.txt:9:") && Catch::Contains("NUL"));
}

TEST_CASE("a line of megabytes is rejected before it is buffered", "[io][birmingham]") {
  const std::string huge(3u << 20, '1');
  CHECK_THAT(error_of("huge.txt", std::string(kHeader) + "0 1 2 3 4\n" + huge + "\n"),
             Catch::Contains("huge.txt:8:") && Catch::Contains("longer than"));
}

TEST_CASE("a header without the closing blank line still finds the rows", "[io][birmingham]") {
  const auto path = test::fresh_dir("birmingham_noblank") / "a.txt";
  test::write_file(path, "Separation= 500\n0 1 2 3 4\n1 5 6 7 8\n");
  const LorBatch all = io::read_all_lors({path});
  REQUIRE(all.size() == 2);
  CHECK(all(1, LorBatch::x2) == 7);
  CHECK(all(1, LorBatch::z2) == 500);
}
