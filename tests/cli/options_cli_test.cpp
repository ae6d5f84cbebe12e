// CLI flags generated from the option tables: strict values, exit code 2 naming the flag,
// provenance listing every option.
#include <catch2/catch.hpp>

#include "cli/cli_test.hpp"
#include "peptflow/io/hdf5.hpp"
#include "peptflow/reconstruct/options.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;

namespace {
std::string sample(const char* name) { return (test::data_dir() / "birmingham" / name).string(); }
}  // namespace

TEST_CASE("reconstruct: a bad option value exits 2 with one line naming the flag",
          "[cli][options]") {
  const auto dir = test::fresh_dir("cli_options_bad");
  const std::string base = "reconstruct '" + sample("sample_2p_static.csv") + "' -o '" +
                           (dir / "out.csv").string() + "' ";
  struct Case {
    std::string flags, expect;
  };
  const Case cases[] = {
      {"--fopt 2", "option '--fopt': must be in (0, 1], got '2'"},
      {"--fopt 0.5x", "option '--fopt': expected a number, got '0.5x'"},
      {"--sample-size 12abc", "option '--sample-size': expected a whole number >= 0, got '12abc'"},
      {"--sample-size -1", "option '--sample-size': expected a whole number >= 0, got '-1'"},
      {"--time-window nan", "option '--time-window': expected a finite number, got 'nan'"},
      {"--method pept-ml", "option '--method': unknown method 'pept-ml'"},
      {"--threads 1e9", "option '--threads': must be in [0, 4096], got '1e9'"},
      // Across options: validate() names the option, the CLI its flag.
      {"--sample-size 100 --overlap 100", "option '--overlap': must be less than sample_size"},
      {"--method multi --sample-size 5000", "option '--sample-size': must be in [2, 4096]"},
      {"--method multi --multi-min-used 1", "option '--multi-min-used': must be >= 2"},
  };
  for (const auto& c : cases) {
    INFO(c.flags);
    const auto r = test::run_cli(base + c.flags, dir);
    CHECK(r.exit_code == 2);
    CHECK(test::line_count(r.err) == 1);
    CHECK_THAT(r.err,
               Catch::StartsWith("peptflow: error: reconstruct: ") && Catch::Contains(c.expect));
    CHECK_FALSE(fs::exists(dir / "out.csv"));
  }
}

TEST_CASE("reconstruct: every table entry is a flag; the provenance lists every result option",
          "[cli][options]") {
  const auto dir = test::fresh_dir("cli_options_prov");
  const auto& table = reconstruct::reconstruct_option_table();
  auto r = test::run_cli("reconstruct --help", dir);
  REQUIRE(r.exit_code == 0);
  for (const auto& e : table.entries()) CHECK_THAT(r.out, Catch::Contains(e.flag() + " "));

  const fs::path out = dir / "loc.h5";
  r = test::run_cli("reconstruct '" + sample("sample_2p_static.csv") + "' -o '" + out.string() +
                        "' --method robust --sample-size 150 --robust-sigma 3 --tracers 2",
                    dir);
  REQUIRE(r.exit_code == 0);
  const auto info = io::probe_hdf5(out);
  const auto it = info.attributes.find("options");
  REQUIRE(it != info.attributes.end());
  const std::string& prov = it->second;
  for (const auto& e : table.entries())
    if (!e.execution_only)
      CHECK_THAT(prov, Catch::Contains(" " + e.name + "=") || Catch::StartsWith(e.name + "="));
    else
      CHECK_THAT(prov, !Catch::Contains(e.name + "="));
  CHECK_THAT(prov, Catch::Contains("method=robust") && Catch::Contains("sample_size=150") &&
                       Catch::Contains("robust_sigma_mm=3") && Catch::Contains("tracers=2") &&
                       Catch::Contains("fopt=0.5"));
}
