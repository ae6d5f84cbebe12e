// Location text of Birmingham `track` / Cape Town `ctrack` (`*.a`), written here with the
// writers' own C format so that the reader meets the exact widths (and touching fields).
#include <catch2/catch.hpp>
#include <cstdio>
#include <string>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/text.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;

namespace {

const char* kHeader =
    "\n"
    "Separation=\n"
    "\n"
    "f(opt) :  0.460\n"
    "\n"
    "Fixed slices:    500 events/slice,    1 locations/slice\n"
    "\n";

std::string row(double t, double x, double y, double z, double e, int n) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%10.1f%10.1f%10.1f%10.1f%10.1f%10.1f%10.2f%5d\n", t, x, y, z, e,
                0.0, 0.0, n);
  return buf;
}

fs::path write(const std::string& name, const std::string& text) {
  const fs::path path = test::fresh_dir("track_text_" + name) / name;
  test::write_file(path, text);
  return path;
}

std::string error_of(const std::string& text) {
  try {
    io::read_all_locations({write("bad.a", text)});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("a ctrack file reads as locations, with its provenance", "[io][track_text]") {
  // The third row fills its x width (-1234567.8 is ten characters): no blank before it.
  const std::string text = std::string(kHeader) + row(12.5, 10.1, -20.2, 30.3, 1.4, 230) +
                           row(25.0, 11.0, -21.0, 31.0, 1.6, 231) +
                           row(37.5, -1234567.8, 99999.9, -9999.9, 12.0, 229) +
                           "      50.0      12.0     -22";  // truncated last row
  const fs::path path = write("run.a", text);
  CHECK(io::detect_format(path) == io::Format::track);
  const io::SourceInfo info = io::probe(path);
  CHECK(info.kind == io::DataKind::locations);
  CHECK(info.attributes.at("fopt") == "0.460");
  CHECK(info.attributes.at("lors_per_sample") == "500");
  CHECK(info.attributes.at("locations_per_sample") == "1");
  CHECK_FALSE(info.separation_mm);

  auto reader = io::open_locations({path});
  LocationBatch all, chunk;
  while (reader->next(chunk, 2)) all.append(chunk);
  REQUIRE(all.size() == 3);
  CHECK(all(0, LocationBatch::t) == 12.5);
  CHECK(all(0, LocationBatch::y) == -20.2);
  CHECK(all(1, LocationBatch::error) == 1.6);
  CHECK(all(1, LocationBatch::n_used) == 231.0);
  CHECK(all(2, LocationBatch::x) == -1234567.8);
  CHECK(all(2, LocationBatch::y) == 99999.9);
  CHECK(all(2, LocationBatch::z) == -9999.9);
  CHECK(reader->counters().at("rows: truncated last row dropped") == 1);
}

TEST_CASE("the column count tells location text from LoR text", "[io][track_text]") {
  const fs::path lors = write("lors.txt", std::string("Separation=   600\n\n") +
                                              "1.0 10.0 20.0 30.0 40.0\n2.0 11 21 31 41\n");
  CHECK(io::detect_format(lors) == io::Format::birmingham);
  const fs::path locs =
      write("locs.txt", std::string("Separation=   600\n\n") + row(1, 2, 3, 4, 5, 6));
  CHECK(io::detect_format(locs) == io::Format::track);
  CHECK(*io::probe(locs).separation_mm == 600.0);
  // A location file is not LoRs: reconstruct says so instead of misreading it.
  CHECK_THROWS_WITH(io::open_lors({locs}), Catch::Contains("holds locations, not LoRs"));
}

TEST_CASE("bad location rows are errors naming the line", "[io][track_text]") {
  const std::string good = row(1, 2, 3, 4, 5, 6);
  CHECK_THAT(error_of(std::string(kHeader) + good + "  2.0 1 2 3 4 5\n" + good),
             Catch::Contains("bad.a:9:") && Catch::Contains("expected 8 fields"));
  CHECK_THAT(error_of(std::string(kHeader) + row(5, 2, 3, 4, 5, 6) + row(4, 2, 3, 4, 5, 6)),
             Catch::Contains(":9:") && Catch::Contains("time runs backwards"));
  CHECK_THAT(error_of(std::string(kHeader) + "     1.0     2.0     3.0     4.0     5.0     0.0"
                                             "    0.00  2.5\n"),
             Catch::Contains("n_used"));
  CHECK_THAT(error_of(std::string(kHeader)), Catch::Contains("no location rows"));
  // Forcing the format on LoR text names the likely mistake.
  const fs::path lors = write("l.txt", "Separation= 600\n\n1 2 3 4 5\n1 2 3 4 5\n");
  CHECK_THROWS_WITH(io::read_all_locations({lors}, {io::Format::track}),
                    Catch::Contains("no location rows"));
}
