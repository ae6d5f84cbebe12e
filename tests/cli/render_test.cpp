// The report page renders in a real browser: headless Chromium (Debian's `chromium`,
// installed by scripts/install-deps.sh) loads report.html from disk, and the test checks
// the DOM it built and the screenshot it took. Without chromium the test FAILS: a report
// nobody checked renders is not tested.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <string>

#include "cli/cli_test.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace {

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

/// Runs a shell command, returns its exit code.
int shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string chromium_command(const fs::path& profile) {
  return "chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
         "--disable-background-networking --disable-component-update --disable-sync "
         "--user-data-dir='" +
         profile.string() + "'";
}

std::uint32_t be32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(s[at + k]);
  return v;
}

}  // namespace

TEST_CASE("report.html renders in headless Chromium with its plots", "[render]") {
  if (shell("command -v chromium >/dev/null 2>&1") != 0)
    FAIL("chromium is not installed: run scripts/install-deps.sh (Debian package 'chromium')");

  const fs::path dir = peptflow::test::fresh_dir("render_report");
  const fs::path out = dir / "out";
  const std::string ini = (peptflow::test::data_dir() / "mill" / "experiment.ini").string();
  // The reconstruction's speed-against-error figure, small and fast.
  const fs::path bench_svg = dir / "bench.svg";
  const auto bench = peptflow::test::run_cli(
      "bench --lors 20000 --sample-sizes 100,200 --fopts 0.5 --corrupt 0.2 --repeat 1 --svg '" +
          bench_svg.string() + "'",
      dir);
  REQUIRE(bench.exit_code == 0);
  const auto run = peptflow::test::run_cli(
      "power '" + ini + "' -o '" + out.string() + "' --bench-svg '" + bench_svg.string() + "'",
      dir);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const std::string url = "file://" + fs::absolute(out / "report.html").string();

  // The DOM as the browser built it: every inline SVG figure parsed into elements.
  const fs::path dom_path = dir / "dom.html";
  REQUIRE(shell(chromium_command(dir / "profile1") + " --dump-dom '" + url + "' > '" +
                dom_path.string() + "' 2>/dev/null") == 0);
  const std::string dom = peptflow::test::read_file(dom_path);
  // 1 power plot + the bench figure + 3 maps (occupancy, velocity, cell power) x (charge +
  // 2 classes).
  CHECK(occurrences(dom, "<svg") == 11);
  CHECK(occurrences(dom, "</svg>") == 11);
  CHECK_THAT(dom, Catch::Contains("Speed against error"));
  CHECK_THAT(dom, Catch::Contains("Measured against estimated power"));
  CHECK_THAT(dom, Catch::Contains("whole charge: occupancy"));
  CHECK_THAT(dom, Catch::Contains("class 6mm: cell power"));
  CHECK_THAT(dom, Catch::Contains("equilibrium surface"));
  CHECK_THAT(dom, Catch::Contains("cataracting"));
  // Cells are drawn as shapes: thousands of them (3 x 540 cells per map kind).
  CHECK(occurrences(dom, "<path") + occurrences(dom, "<polygon") + occurrences(dom, "<rect") >
        3000);

  // A screenshot: a PNG of the requested size, not blank. A blank 1200 x 3000 page
  // compresses to a few kB; the report's colour maps give several hundred kB.
  const fs::path png = dir / "report.png";
  REQUIRE(shell(chromium_command(dir / "profile2") + " --screenshot='" + png.string() +
                "' --window-size=1200,3000 '" + url + "' >/dev/null 2>&1") == 0);
  REQUIRE(fs::exists(png));
  const std::string bytes = peptflow::test::read_file(png);
  REQUIRE(bytes.size() > 33);
  CHECK(bytes.substr(1, 3) == "PNG");
  CHECK(be32(bytes, 16) == 1200);  // IHDR width
  CHECK(be32(bytes, 20) == 3000);  // IHDR height
  CHECK(bytes.size() > 100000);
}
