// End to end: LIGGGHTS runs the tiny lab-mill case (scripts/dem/run_case.sh --preset tiny,
// a few hundred beads, about 10 s), and its dumps and torque log go through the readers.
// Fails (does not skip) when liggghts is missing: install it with scripts/install-liggghts.sh.
//
// Physics checked (frame of scripts/dem: axis +y, gravity -z, shell turning +omega about
// +y, so the charge rises on the -x side):
//  - the particle count is conserved and every bead stays inside the shell;
//  - once turning, the charge's centre of mass moves to the rising side (x < 0);
//  - the charge's mean torque on the shell about +y is negative (shell power -T omega > 0)
//    and balances gravity's torque about the axis, T = m g x_com (steady state: the charge's
//    angular momentum does not grow), from two independent outputs (mesh forces, dump);
//  - per class (one copy of the shell mesh per bead type, scripts/dem/make_case.py): the
//    class torques add up to the logged total, and each class mesh's force is exactly minus
//    the wall forces on that class's beads (the same contacts seen from the particles), so
//    no contact is lost or given to the wrong class.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "peptflow/io/liggghts.hpp"
#include "peptflow/power/shell_power.hpp"
#include "test_util.hpp"

using namespace peptflow;
using namespace peptflow::io;

namespace {

// "variable NAME equal VALUE" lines of case_vars.in.
std::map<std::string, double> read_case_vars(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::map<std::string, double> vars;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string kw, name, eq;
    double v = 0;
    if (ss >> kw >> name >> eq >> v && kw == "variable" && eq == "equal") vars[name] = v;
  }
  return vars;
}

// Column `name` of a fix ave/time log, read like the torque.
std::vector<double> log_column(const std::filesystem::path& path, TorqueReadOptions o,
                               const std::string& name) {
  o.column = name;
  return read_torque_log(path, o).torque_Nm;
}

// Per-class torques (torque_types.txt: f_shell<k>[5]) against the total (torque.txt: v_Ty),
// and force_check.txt: each class mesh's force (x, z) against minus the sum of the wall forces
// on that class's beads (fix wall/gran store_force), step by step.
void check_class_torques(const std::filesystem::path& dir, const TorqueReadOptions& to,
                         const TorqueSeries& total, double omega, double rotate_s,
                         const power::ShellPower& p) {
  const std::vector<double> t1 = log_column(dir / "torque_types.txt", to, "f_shell1[5]");
  const std::vector<double> t2 = log_column(dir / "torque_types.txt", to, "f_shell2[5]");
  REQUIRE(t1.size() == total.torque_Nm.size());
  REQUIRE(t2.size() == total.torque_Nm.size());
  double rms = 0, worst = 0;
  TorqueSeries sum = total;
  for (std::size_t i = 0; i < t1.size(); ++i) {
    sum.torque_Nm[i] = t1[i] + t2[i];
    rms += total.torque_Nm[i] * total.torque_Nm[i];
    worst = std::max(worst, std::abs(sum.torque_Nm[i] - total.torque_Nm[i]));
  }
  rms = std::sqrt(rms / static_cast<double>(t1.size()));
  // Both files print 6 significant digits: rows agree to rounding (1e-5 of the rms).
  CHECK(worst < 1e-4 * rms);
  const power::ShellPower ps = power::shell_power(sum, omega, 0.5, rotate_s, 0.1);
  INFO("class torques sum to " << ps.mean_torque_Nm << " N m, total " << p.mean_torque_Nm);
  CHECK(ps.mean_torque_Nm == Approx(p.mean_torque_Nm).epsilon(0.01));
  for (const char* k : {"1", "2"}) {
    for (const char* axis : {"1", "3"}) {
      const std::string c = std::string(axis) == "1" ? "v_fxa" : "v_fza";
      const auto mesh =
          log_column(dir / "force_check.txt", to, std::string("f_shell") + k + "[" + axis + "]");
      const auto beads = log_column(dir / "force_check.txt", to, c + k);
      REQUIRE(mesh.size() == beads.size());
      REQUIRE(mesh.size() > 100);
      double scale = 0, diff = 0;
      for (std::size_t i = 0; i < mesh.size(); ++i) {
        scale = std::max(scale, std::abs(mesh[i]));
        diff = std::max(diff, std::abs(mesh[i] - beads[i]));
      }
      INFO("class " << k << " axis " << axis << ": max |mesh - beads| " << diff << " N of " << scale
                    << " N");
      CHECK(scale > 1e-3);  // the class does press on the shell (~0.1-1 N)
      CHECK(diff < 1e-5 * scale);
    }
  }
}

}  // namespace

TEST_CASE("liggghts: tiny mill end to end through the readers") {
  const std::filesystem::path source = test::data_dir().parent_path();
  const std::filesystem::path dir = test::fresh_dir("liggghts_tiny_mill");
  const std::string cmd = "bash '" + (source / "scripts/dem/run_case.sh").string() + "' '" +
                          dir.string() + "' --preset tiny > '" + (dir / "run.txt").string() +
                          "' 2>&1";
  const int status = std::system(cmd.c_str());
  INFO("run_case.sh output:\n" << test::read_file(dir / "run.txt"));
  REQUIRE(status == 0);  // 3 << 8: liggghts not installed (scripts/install-liggghts.sh)

  auto vars = read_case_vars(dir / "case_vars.in");
  REQUIRE(vars.count("dt"));
  const double dt = vars["dt"], omega = vars["omega"], R_mm = vars["R"] * 1e3,
               L_mm = vars["L"] * 1e3;
  const auto start = static_cast<std::int64_t>(vars["settle_steps"]);
  const double rotate_s = vars["rotate_steps"] * dt;
  constexpr double kDensity = 2500.0;  // kg/m^3, the tiny preset's glass
  constexpr double kG = 9.81;

  DumpReadOptions o;
  o.dt_s = dt;
  o.step_origin = start;  // t = 0 when the shell starts to turn
  LiggghtsDumpReader reader({dir / "dump.mill"}, o);
  LocationBatch b;
  DumpStep step;
  std::uint64_t atoms = 0;
  std::size_t steps = 0, late_steps = 0;
  double worst_outside_mm = -1e9, late_xcom = 0, late_zcom = 0, mass = 0;
  while (reader.next_step(b, step)) {
    ++steps;
    if (atoms == 0) atoms = step.atoms;
    REQUIRE(step.atoms == atoms);
    REQUIRE(b.size() == atoms);
    const auto& radius = b.find_extra("radius")->values;
    double sx = 0, sz = 0, sm = 0;
    for (std::size_t i = 0; i < b.size(); ++i) {
      const double x = b(i, LocationBatch::x), y = b(i, LocationBatch::y),
                   z = b(i, LocationBatch::z);
      worst_outside_mm = std::max(worst_outside_mm, std::hypot(x, z) + radius[i] - R_mm);
      REQUIRE(y >= 0.0);  // wrapped into the periodic slice
      REQUIRE(y < L_mm);
      const double m = kDensity * 4.0 / 3.0 * std::numbers::pi * std::pow(radius[i] * 1e-3, 3);
      sx += m * x;
      sz += m * z;
      sm += m;
    }
    mass = sm;
    // Average the centre of mass over the same window as the torque below.
    if (step.time_ms > 500.0) {
      late_xcom += sx / sm;
      late_zcom += sz / sm;
      ++late_steps;
    }
  }
  INFO(atoms << " beads, " << steps << " dumps, charge " << mass << " kg");
  CHECK(atoms > 200);
  CHECK(atoms < 1000);
  REQUIRE(late_steps > 10);
  // Beads may overlap the shell by the Hertz deformation (~0.01 mm here); 0.5 mm is a
  // quarter of the smallest radius: anything more is a bead through the wall.
  CHECK(worst_outside_mm < 0.5);
  late_xcom /= static_cast<double>(late_steps);
  late_zcom /= static_cast<double>(late_steps);
  INFO("centre of mass x " << late_xcom << " mm, z " << late_zcom << " mm");
  // Rising side is -x; 5 mm is 10% of R, well beyond the scatter of a settled bed (< 1 mm).
  CHECK(late_xcom < -5.0);
  CHECK(late_zcom < 0.0);

  TorqueReadOptions to;
  to.dt_s = dt;
  to.step_origin = start;
  to.column = "v_Ty";  // the sum of the class meshes' T_y
  const TorqueSeries torque = read_torque_log(dir / "torque.txt", to);
  REQUIRE(torque.time_s.back() == Approx(rotate_s));
  const power::ShellPower p = power::shell_power(torque, omega, 0.5, rotate_s, 0.1);
  INFO("mean torque " << p.mean_torque_Nm << " N m, power " << p.power_W << " +- " << p.stderr_W
                      << " W");
  CHECK(p.mean_torque_Nm < 0.0);
  CHECK(p.power_W > 3.0 * p.stderr_W);
  // Torque balance about the axis: T_y = m g x_com (x_com < 0 gives T_y < 0). The charge's
  // angular momentum fluctuates about a mean; over 0.7 s the block standard error of the
  // mean torque is ~3%, so 10% is about three standard errors.
  const double expected = mass * kG * late_xcom * 1e-3;
  CHECK(p.mean_torque_Nm == Approx(expected).epsilon(0.10));
  check_class_torques(dir, to, torque, omega, rotate_s, p);
}
