// The LIGGGHTS dump and torque readers on hand-written text with known values.
#include "peptflow/io/liggghts.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "peptflow/core/error.hpp"
#include "peptflow/power/shell_power.hpp"
#include "test_util.hpp"

using namespace peptflow;
using namespace peptflow::io;
using peptflow::test::fresh_dir;
using peptflow::test::write_file;

namespace {

// Two steps of three beads; the ATOMS columns are in a shuffled order, with an unused one.
// Line numbers: step 1 header lines 1-9, rows 10-12; step 2 header 13-21, rows 22-24.
const char* kDump =
    "ITEM: TIMESTEP\n"
    "1000\n"
    "ITEM: NUMBER OF ATOMS\n"
    "3\n"
    "ITEM: BOX BOUNDS ff pp ff\n"
    "-0.06 0.06\n"
    "0 0.012\n"
    "-0.06 0.06\n"
    "ITEM: ATOMS x vz id radius y fx type z vx vy\n"
    "0.010 0.5 1 0.002 0.001 9 1 -0.020 0.1 0.2\n"
    "-0.015 0.0 2 0.003 0.0125 9 2 -0.030 0.0 0.0\n"
    "0.001 -1.5 3 0.002 -0.0005 9 1 0.040 2.0 3.0\n"
    "ITEM: TIMESTEP\n"
    "1500\n"
    "ITEM: NUMBER OF ATOMS\n"
    "3\n"
    "ITEM: BOX BOUNDS ff pp ff\n"
    "-0.06 0.06\n"
    "0 0.012\n"
    "-0.06 0.06\n"
    "ITEM: ATOMS x vz id radius y fx type z vx vy\n"
    "0.011 0.5 1 0.002 0.002 9 1 -0.021 0.1 0.2\n"
    "-0.016 0.0 2 0.003 0.003 9 2 -0.031 0.0 0.0\n"
    "0.002 -1.5 3 0.002 0.004 9 1 0.041 2.0 3.0\n";

DumpReadOptions si_options() {
  DumpReadOptions o;
  o.dt_s = 2e-5;
  return o;
}

double extra(const LocationBatch& b, const char* name, std::size_t row) {
  const ExtraColumn* e = b.find_extra(name);
  REQUIRE(e != nullptr);
  return e->values.at(row);
}

// The InputError thrown by reading the whole of `text`.
InputError read_error(const std::string& text, DumpReadOptions o = si_options()) {
  const auto dir = fresh_dir("liggghts_error");
  write_file(dir / "bad.dump", text);
  try {
    LiggghtsDumpReader r({dir / "bad.dump"}, o);
    LocationBatch b;
    while (r.next(b, 1000)) {
    }
  } catch (const InputError& e) {
    return e;
  }
  FAIL("no InputError for bad dump text");
  throw;
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  REQUIRE(p != std::string::npos);
  return s.replace(p, from.size(), to);
}

}  // namespace

TEST_CASE("dump custom: columns in any order, SI converted to ms and mm") {
  const auto dir = fresh_dir("liggghts_order");
  write_file(dir / "a.dump", kDump);
  LiggghtsDumpReader r({dir / "a.dump"}, si_options());
  LocationBatch b;
  DumpStep step;
  REQUIRE(r.next_step(b, step));
  CHECK(step.timestep == 1000);
  CHECK(step.atoms == 3);
  CHECK(step.line == 1);
  CHECK(step.periodic[1]);
  CHECK_FALSE(step.periodic[0]);
  CHECK(step.hi_mm[1] == Approx(12.0));
  REQUIRE(b.size() == 3);
  // t = 1000 * 2e-5 s = 20 ms; x = 0.010 m = 10 mm.
  CHECK(b(0, LocationBatch::t) == Approx(20.0));
  CHECK(b(0, LocationBatch::x) == Approx(10.0));
  CHECK(b(0, LocationBatch::y) == Approx(1.0));
  CHECK(b(0, LocationBatch::z) == Approx(-20.0));
  CHECK(b(0, LocationBatch::error) == 0.0);
  CHECK(extra(b, "tracer", 0) == 1.0);
  CHECK(extra(b, "type", 1) == 2.0);
  CHECK(extra(b, "radius", 1) == Approx(3.0));
  CHECK(extra(b, "vx", 2) == Approx(2.0));  // m/s = mm/ms: unchanged
  CHECK(extra(b, "vy", 2) == Approx(3.0));
  CHECK(extra(b, "vz", 2) == Approx(-1.5));
  CHECK(b.find_extra("fx") == nullptr);  // unused columns are not carried
  // Periodic y: 0.0125 m lies outside [0, 12) mm and wraps to 0.5 mm; -0.5 mm to 11.5 mm.
  CHECK(b(1, LocationBatch::y) == Approx(0.5));
  CHECK(b(2, LocationBatch::y) == Approx(11.5));
  REQUIRE(r.next_step(b, step));
  CHECK(step.timestep == 1500);
  CHECK(b(2, LocationBatch::t) == Approx(30.0));
  CHECK(b(2, LocationBatch::z) == Approx(41.0));
  CHECK_FALSE(r.next_step(b, step));
  CHECK(r.counters().at("steps") == 2);
  CHECK(r.counters().at("selected") == 6);
}

TEST_CASE("dump custom: options for units, time origin and wrapping") {
  const auto dir = fresh_dir("liggghts_units");
  write_file(dir / "a.dump", kDump);
  DumpReadOptions o = si_options();
  o.length_to_mm = 1.0;  // a dump already in mm
  o.step_origin = 1000;
  o.wrap_periodic = false;
  LiggghtsDumpReader r({dir / "a.dump"}, o);
  LocationBatch b;
  REQUIRE(r.next(b, 100));
  REQUIRE(b.size() == 6);
  CHECK(b(0, LocationBatch::t) == Approx(0.0).margin(1e-12));
  CHECK(b(3, LocationBatch::t) == Approx(10.0));
  CHECK(b(0, LocationBatch::x) == Approx(0.010));
  CHECK(b(1, LocationBatch::y) == Approx(0.0125));  // not wrapped
  o.dt_s = -1.0;
  CHECK_THROWS_AS(LiggghtsDumpReader({dir / "a.dump"}, o), OptionError);
  // Without dt and without ITEM: TIME the time is unknown: an error naming the line.
  o.dt_s = 0.0;
  try {
    LiggghtsDumpReader bad({dir / "a.dump"}, o);
    FAIL("no error without dt");
  } catch (const InputError& e) {
    CHECK(e.position() == 2);
    CHECK(std::string(e.what()).find("dt_s") != std::string::npos);
  }
  // ITEM: TIME supplies the time itself.
  write_file(dir / "t.dump", std::string("ITEM: TIME\n0.25\n") + kDump);
  LiggghtsDumpReader rt({dir / "t.dump"}, o);
  REQUIRE(rt.next(b, 1));
  CHECK(b(0, LocationBatch::t) == Approx(250.0));
}

TEST_CASE("dump custom: selection by type, radius and id") {
  const auto dir = fresh_dir("liggghts_select");
  write_file(dir / "a.dump", kDump);
  LocationBatch b;
  DumpStep step;
  {
    DumpReadOptions o = si_options();
    o.select.types = {1};
    LiggghtsDumpReader r({dir / "a.dump"}, o);
    REQUIRE(r.next_step(b, step));
    REQUIRE(b.size() == 2);
    CHECK(extra(b, "tracer", 0) == 1.0);
    CHECK(extra(b, "tracer", 1) == 3.0);
  }
  {
    DumpReadOptions o = si_options();
    o.select.radius_min_mm = 2.5;  // only the 3 mm bead
    LiggghtsDumpReader r({dir / "a.dump"}, o);
    REQUIRE(r.next_step(b, step));
    REQUIRE(b.size() == 1);
    CHECK(extra(b, "tracer", 0) == 2.0);
  }
  {
    DumpReadOptions o = si_options();
    o.select.ids = {3};  // a virtual tracer: one row per step
    LiggghtsDumpReader r({dir / "a.dump"}, o);
    LocationBatch all;
    while (r.next(b, 100)) all.append(b);
    REQUIRE(all.size() == 2);
    CHECK(all(0, LocationBatch::x) == Approx(1.0));
    CHECK(all(1, LocationBatch::x) == Approx(2.0));
    CHECK(all(1, LocationBatch::t) == Approx(30.0));
  }
  {
    DumpReadOptions o = si_options();
    o.select.types = {2};
    o.select.ids = {1, 3};  // criteria combine with AND: nothing left
    LiggghtsDumpReader r({dir / "a.dump"}, o);
    CHECK_FALSE(r.next(b, 100));
    CHECK(b.empty());
  }
}

TEST_CASE("dump custom: chunked reading equals whole-step reading, across files") {
  const auto dir = fresh_dir("liggghts_chunks");
  write_file(dir / "a.dump", kDump);
  // A second file continuing the stream (later steps).
  write_file(dir / "b.dump", replace(replace(kDump, "1000\n", "2000\n"), "1500\n", "2500\n"));
  const std::vector<std::filesystem::path> files{dir / "a.dump", dir / "b.dump"};
  LocationBatch whole, part, b;
  DumpStep step;
  LiggghtsDumpReader rs(files, si_options());
  while (rs.next_step(b, step)) whole.append(b);
  REQUIRE(whole.size() == 12);
  CHECK(whole(11, LocationBatch::t) == Approx(50.0));
  for (std::size_t chunk : {1u, 2u, 5u, 1000u}) {
    LiggghtsDumpReader r(files, si_options());
    LocationBatch all;
    while (r.next(part, chunk)) {
      CHECK(part.size() <= chunk);
      all.append(part);
    }
    CHECK(all == whole);
  }
}

TEST_CASE("dump custom: errors name the file and line") {
  // NUMBER OF ATOMS promises 4 rows, 3 follow: reported at the next ITEM line (13).
  InputError e = read_error(replace(kDump, "3\nITEM: BOX", "4\nITEM: BOX"));
  CHECK(e.position() == 13);
  CHECK(e.reason().find("declares 4 atoms but only 3 rows") != std::string::npos);
  CHECK(e.path().find("bad.dump") != std::string::npos);
  // ... and at the end of the file: the last line.
  e = read_error(std::string(kDump).substr(0, std::string(kDump).rfind("0.002 -1.5")));
  CHECK(e.position() == 23);
  CHECK(e.reason().find("only 2 rows") != std::string::npos);
  // A non-numeric field (line 11), a NaN (line 12).
  e = read_error(replace(kDump, "-0.015 0.0 2", "-0.015 0.0 two"));
  CHECK(e.position() == 11);
  CHECK(e.reason().find("id") != std::string::npos);
  e = read_error(
      replace(kDump, "0.001 -1.5 3 0.002 -0.0005 9 1 0.040", "0.001 -1.5 3 0.002 -0.0005 9 1 nan"));
  CHECK(e.position() == 12);
  CHECK(e.reason().find("non-finite") != std::string::npos);
  // ... also in a row the selection drops (id 3 is not selected).
  DumpReadOptions only1 = si_options();
  only1.select.ids = {1};
  e = read_error(
      replace(kDump, "0.001 -1.5 3 0.002 -0.0005 9 1 0.040", "0.001 -1.5 3 0.002 -0.0005 9 1 nan"),
      only1);
  CHECK(e.position() == 12);
  // A row with a missing field.
  e = read_error(replace(kDump, "0.1 0.2\n-0.015", "0.1\n-0.015"));
  CHECK(e.position() == 10);
  // A missing required column, named.
  e = read_error(replace(kDump, "ITEM: ATOMS x vz id", "ITEM: ATOMS x vz ident"));
  CHECK(e.position() == 9);
  CHECK(e.reason().find("'id'") != std::string::npos);
  // Timesteps going backwards: reported at the timestep's line (14).
  e = read_error(replace(kDump, "1500\n", "900\n"));
  CHECK(e.position() == 14);
  CHECK(e.reason().find("backwards") != std::string::npos);
  // Not a dump at all.
  e = read_error("id x y z\n1 2 3 4\n");
  CHECK(e.position() == 1);
  // A selection by radius needs the radius column.
  DumpReadOptions o = si_options();
  o.select.radius_max_mm = 2.0;
  e = read_error(
      replace(replace(kDump, " radius y", " y"), "ATOMS x vz id radius", "ATOMS x vz id"), o);
  CHECK(e.position() == 9);
}

TEST_CASE("torque log: column by name, SI time, shell power with block standard error") {
  const auto dir = fresh_dir("liggghts_torque");
  // 8 rows every 250 steps (5 ms at dt = 2e-5 s), rotation from step 1000.
  std::string text =
      "# Time-averaged data for fix tq\n"
      "# TimeStep f_shell[1] f_shell[2] f_shell[3] f_shell[4] f_shell[5] f_shell[6]\n";
  // Block means over (0, 10], (10, 20], ... ms: -2, -1, -3, -2 N*m.
  const double ty[8] = {-1.0, -3.0, -1.0, -1.0, -2.0, -4.0, -3.0, -1.0};
  for (int k = 0; k < 8; ++k)
    text += std::to_string(1000 + 250 * (k + 1)) + " 0.1 0.2 -0.5 0.01 " + std::to_string(ty[k]) +
            " 0.03\n";
  write_file(dir / "torque.txt", text);
  TorqueReadOptions o;
  o.dt_s = 2e-5;
  o.step_origin = 1000;
  const TorqueSeries s = read_torque_log(dir / "torque.txt", o);
  REQUIRE(s.time_s.size() == 8);
  CHECK(s.time_s[0] == Approx(0.005));
  CHECK(s.time_s[7] == Approx(0.040));
  CHECK(s.torque_Nm[5] == Approx(-4.0));
  const double omega = 5.0;
  const power::ShellPower p = power::shell_power(s, omega, 0.0, 0.040, 0.010);
  CHECK(p.rows == 8);
  CHECK(p.blocks == 4);
  CHECK(p.mean_torque_Nm == Approx(-2.0));
  CHECK(p.power_W == Approx(10.0));  // P = -T * omega
  // SE = omega * sd(-2, -1, -3, -2) / sqrt(4) = 5 * sqrt(2/3) / 2.
  CHECK(p.stderr_W == Approx(5.0 * std::sqrt(2.0 / 3.0) / 2.0));
  // A window of the last 20 ms only: rows 5..8, mean -2.5.
  const power::ShellPower q = power::shell_power(s, omega, 0.020, 0.040, 0.010);
  CHECK(q.rows == 4);
  CHECK(q.power_W == Approx(12.5));
  CHECK_THROWS_AS(power::shell_power(s, omega, 0.04, 0.02, 0.01), OptionError);
  CHECK_THROWS_AS(power::shell_power(s, omega, 0.0, 0.04, 0.0), OptionError);
  CHECK_THROWS_AS(power::shell_power(s, omega, 1.0, 2.0, 0.1), Error);

  // Another column by name; an unknown column and bad rows are errors naming the line.
  o.column = "f_shell[3]";
  CHECK(read_torque_log(dir / "torque.txt", o).torque_Nm[0] == Approx(-0.5));
  o.column = "f_wall[5]";
  try {
    read_torque_log(dir / "torque.txt", o);
    FAIL("no error for an unknown column");
  } catch (const InputError& e) {
    CHECK(e.position() == 2);
  }
  o.column = "f_shell[5]";
  write_file(dir / "bad.txt",
             replace(text, "1750 0.1 0.2 -0.5 0.01 -1.000000", "1750 0.1 0.2 -0.5 0.01 nan"));
  CHECK_THROWS_AS(read_torque_log(dir / "bad.txt", o), InputError);
  write_file(dir / "back.txt", replace(text, "1750 0.1", "1100 0.1"));
  try {
    read_torque_log(dir / "back.txt", o);
    FAIL("no error for steps running backwards");
  } catch (const InputError& e) {
    CHECK(e.position() == 5);
  }
}

TEST_CASE("dump custom: the stored tiny-mill sample (data-samples/dem/tiny)") {
  const auto dir = peptflow::test::data_dir() / "dem" / "tiny";
  DumpReadOptions o = si_options();
  o.step_origin = 15000;  // case.json: rotation_start_step
  o.select.ids = {42};    // one bead as a virtual tracer
  LiggghtsDumpReader tracer({dir / "dump.mill"}, o);
  LocationBatch b, track;
  while (tracer.next(b, 7)) track.append(b);
  // 61 dumps every 1000 steps (20 ms) from the start of rotation to 1.2 s.
  REQUIRE(track.size() == 61);
  CHECK(track(0, LocationBatch::t) == Approx(0.0).margin(1e-9));
  CHECK(track(60, LocationBatch::t) == Approx(1200.0));
  for (std::size_t i = 0; i < track.size(); ++i) {
    CHECK(extra(track, "tracer", i) == 42.0);
    CHECK(std::hypot(track(i, LocationBatch::x), track(i, LocationBatch::z)) < 50.0);
  }
  // By class: type 1 = 4 mm, type 2 = 6 mm beads, equal mass fractions, so the count of
  // small beads is (6/4)^3 = 3.4 times that of large ones (up to the last inserted bead).
  o.select.ids.clear();
  std::size_t n[2] = {0, 0};
  for (int type : {1, 2}) {
    o.select.types = {type};
    LiggghtsDumpReader r({dir / "dump.mill"}, o);
    DumpStep step;
    REQUIRE(r.next_step(b, step));
    CHECK(step.atoms == 329);
    n[type - 1] = b.size();
    for (std::size_t i = 0; i < b.size(); ++i)
      CHECK(extra(b, "radius", i) == Approx(type == 1 ? 2.0 : 3.0));
  }
  CHECK(n[0] + n[1] == 329);
  CHECK(static_cast<double>(n[0]) / static_cast<double>(n[1]) == Approx(3.375).epsilon(0.1));

  TorqueReadOptions to;
  to.dt_s = 2e-5;
  to.step_origin = 15000;
  const TorqueSeries s = read_torque_log(dir / "torque.txt", to);
  REQUIRE(s.time_s.size() == 240);  // every 250 steps (5 ms) for 1.2 s
  const power::ShellPower p = power::shell_power(s, 10.113084004649936, 0.5, 1.2, 0.1);
  CHECK(p.power_W > 0.0);
}
