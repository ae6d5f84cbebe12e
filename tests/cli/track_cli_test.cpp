// Tests of `peptflow track`: runs the binary on a synthetic two-tracer CSV.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <set>
#include <utility>
#include <vector>

#include "cli/cli_test.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "test_util.hpp"
#include "track/scenes.hpp"

using namespace peptflow;

TEST_CASE("cli track: two tracers to a CSV with tracer and velocity columns", "[track][cli]") {
  const auto dir = test::fresh_dir("track_cli");
  test::SceneOptions so;
  so.duration_ms = 2000.0;
  so.dropout = 0.05;
  so.seed = 2;
  const auto scene = test::make_scene({test::circle({-100, 0, 0}, 60, test::kOmega42, 0.0),
                                       test::circle({100, 0, 0}, 60, test::kOmega42, 1.0)},
                                      so);
  {
    auto w = io::create_location_writer(dir / "in.csv");
    w->write(scene);
    w->commit();
  }
  const auto run = test::run_cli(fmt::format("track '{}' -o '{}' --tracers 2 --max-error 5",
                                             (dir / "in.csv").string(), (dir / "out.csv").string()),
                                 dir);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  CHECK(run.out.find("2 tracers") != std::string::npos);
  const auto out = io::read_all_locations({dir / "out.csv"});
  REQUIRE(out.find_extra("tracer"));
  REQUIRE(out.find_extra("vx"));
  REQUIRE(out.find_extra("vz"));
  const std::set<double> ids(out.find_extra("tracer")->values.begin(),
                             out.find_extra("tracer")->values.end());
  CHECK(ids == std::set<double>{1.0, 2.0});
  CHECK(test::score(out).switches == 0);
  CHECK(out.size() > scene.size() * 9 / 10);

  // Bad options: one line naming the option, no output file.
  const auto bad = test::run_cli(fmt::format("track '{}' -o '{}' --degree 5",
                                             (dir / "in.csv").string(), (dir / "bad.csv").string()),
                                 dir);
  CHECK(bad.exit_code == 2);  // an option error is a usage error
  CHECK(bad.err.find("'--degree'") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "bad.csv"));
  const auto even =
      test::run_cli(fmt::format("track '{}' -o '{}' --window 10", (dir / "in.csv").string(),
                                (dir / "bad.csv").string()),
                    dir);
  CHECK(even.exit_code == 2);
  CHECK(even.err.find("'--window'") != std::string::npos);
  // The flag the user typed, never the library's field name (expected_tracers, ...).
  for (const auto& [flag, value] :
       std::vector<std::pair<std::string, std::string>>{{"--tracers", "5000"},
                                                        {"--max-speed", "0"},
                                                        {"--relink-gap-ms", "-3"},
                                                        {"--prediction", "psychic"}}) {
    const auto r = test::run_cli(fmt::format("track '{}' -o '{}' {} {}", (dir / "in.csv").string(),
                                             (dir / "bad.csv").string(), flag, value),
                                 dir);
    INFO(flag << ": " << r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("option '" + flag + "'") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir / "bad.csv"));
  }
}
