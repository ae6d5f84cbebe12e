// Measured net power: whole revolutions only, exact answers for piecewise-linear logs.
#include "peptflow/power/measured.hpp"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "peptflow/core/error.hpp"
#include "test_util.hpp"

using namespace peptflow;
using namespace peptflow::power;

namespace {
constexpr double kPi = std::numbers::pi;

/// Triangle wave of period 1 and zero mean, peak +-1 (piecewise linear, breakpoints at
/// multiples of 1/4).
double triangle(double u) {
  const double f = u - std::floor(u);
  return f < 0.25 ? 4 * f : f < 0.75 ? 2 - 4 * f : 4 * f - 4;
}
}  // namespace

TEST_CASE("measured: constant speed, only whole revolutions are averaged", "[power][measured]") {
  // 60 rpm = 1 rev/s. Torque T0 + A tri(t) (zero mean over each revolution), then during
  // the last partial revolution (t in [10, 10.4]) an extra +50 N m that must be dropped.
  const double T0 = 12.0, A = 3.0, Te = 2.0, N = 60.0;
  TimeSeries log;
  for (int k = 0; k <= 1040; ++k) {
    const double t = k * 0.01;
    log.t_s.push_back(t);
    log.value.push_back(T0 + A * triangle(t) + (t > 10.0 ? 50.0 : 0.0));
  }
  MeasuredOptions o;
  o.revolutions_per_block = 5;
  const MeasuredPower m = measured_power(log, Signal::of(N), Signal::of(Te), o);
  CHECK(m.revolutions == 10);
  CHECK(m.t_end_s == Approx(10.0).epsilon(1e-12));
  CHECK(m.dropped_s == Approx(0.4).epsilon(1e-9));
  // Trapezoid/Simpson integration is exact for a piecewise-linear log sampled at its breakpoints.
  CHECK(m.net_power_w == Approx(2 * kPi * N / 60 * (T0 - Te)).epsilon(1e-12));
  CHECK(m.mean_net_torque_nm == Approx(T0 - Te).epsilon(1e-12));
  CHECK(m.mean_speed_rpm == Approx(N).epsilon(1e-12));
  REQUIRE(m.revolution_power_w.size() == 10);
  for (double p : m.revolution_power_w) CHECK(p == Approx(2 * kPi * (T0 - Te)).epsilon(1e-12));
  CHECK(m.blocks == 2);
  CHECK(m.stderr_w == Approx(0.0).margin(1e-9));
  // A naive average over every sample would include the partial revolution.
  double naive = 0.0;
  for (double v : log.value) naive += v;
  naive /= static_cast<double>(log.value.size());
  CHECK(std::abs(2 * kPi * (naive - Te) - m.net_power_w) > 5.0);
}

TEST_CASE("measured: a speed ramp counts revolutions by integrating speed", "[power][measured]") {
  // N(t) = 30 + 6 t rpm: phi(t) = t/2 + t^2/20 revolutions, phi(10) = 10 exactly, phi(10.5)
  // = 10.76: 10 whole revolutions ending at t = 10 s. Mean speed over [0, 10] = 60 rpm;
  // constant net torque 7 - 2 = 5 N m -> P = (2 pi / 60) * 60 * 5 = 10 pi W.
  TimeSeries torque, speed;
  for (int k = 0; k <= 105; ++k) {
    torque.t_s.push_back(k * 0.1);
    torque.value.push_back(7.0);
  }
  for (int k = 0; k <= 11; ++k) {
    speed.t_s.push_back(k * 1.0);
    speed.value.push_back(30.0 + 6.0 * k);
  }
  const MeasuredPower m = measured_power(torque, Signal::of(speed), Signal::of(2.0));
  CHECK(m.revolutions == 10);
  CHECK(m.t_end_s == Approx(10.0).epsilon(1e-9));
  CHECK(m.mean_speed_rpm == Approx(60.0).epsilon(1e-9));
  CHECK(m.net_power_w == Approx(2 * kPi / 60 * 60.0 * 5.0).epsilon(1e-9));
  // First revolution: phi = 1 at t^2 + 10 t - 20 = 0 -> t = -5 + sqrt(45).
  const double t1 = -5.0 + std::sqrt(45.0);
  const double mean_n1 = 30.0 + 3.0 * t1;  // linear speed: mean = value at the middle
  CHECK(m.revolution_power_w[0] == Approx(2 * kPi / 60 * mean_n1 * 5.0).epsilon(1e-9));
  CHECK(m.blocks == 10);  // 10 revolutions < 2 blocks of 10: one revolution per block
}

TEST_CASE("measured: block standard error from whole-revolution blocks", "[power][measured]") {
  // 40 revolutions at 60 rpm; revolution k has net torque 10 + d_k with d_k = +-1
  // alternating in blocks of 10 revolutions: block means 10 +- 1, stderr = sd/sqrt(4).
  TimeSeries log;
  for (int k = 0; k <= 4000; ++k) {
    const double t = k * 0.01;
    const int rev = std::min(39, static_cast<int>(std::floor(t + 1e-9)));
    const double d = (rev / 10) % 2 == 0 ? 1.0 : -1.0;
    log.t_s.push_back(t);
    log.value.push_back(10.0 + d);
  }
  const MeasuredPower m = measured_power(log, Signal::of(60.0), Signal::of(0.0));
  CHECK(m.revolutions == 40);
  CHECK(m.blocks == 4);
  // Block means are 2 pi (10 +- 1) up to the one sample straddling each change (0.01 s of 10 s).
  const double sd = 2 * kPi * std::sqrt(4.0 / 3.0);
  CHECK(m.stderr_w == Approx(sd / 2.0).epsilon(0.01));
  CHECK(m.net_torque_stderr_nm == Approx(std::sqrt(4.0 / 3.0) / 2.0).epsilon(0.01));
  MeasuredOptions o;
  o.empty_torque_stderr_nm = 0.5;
  const MeasuredPower e = measured_power(log, Signal::of(60.0), Signal::of(0.0), o);
  CHECK(e.stderr_w == Approx(std::hypot(m.stderr_w, 2 * kPi * 0.5)).epsilon(1e-9));
}

TEST_CASE("measured: log readers and errors", "[power][measured]") {
  const auto dir = test::fresh_dir("measured_logs");
  test::write_file(dir / "torque.csv", "time_s,torque_Nm,comment\n0,1.5,0\n0.5,2.5,1\n1.0,3.5,2\n");
  const TimeSeries t = read_torque_log(dir / "torque.csv");
  CHECK(t.t_s == std::vector<double>{0.0, 0.5, 1.0});
  CHECK(t.value == std::vector<double>{1.5, 2.5, 3.5});
  CHECK(t.at(0.25) == Approx(2.0));
  CHECK_THROWS_AS(t.at(2.0), Error);
  test::write_file(dir / "speed.tsv", "# time_s speed_rpm\n0 40\n1 41\n");
  CHECK(read_speed_log(dir / "speed.tsv").value == std::vector<double>{40.0, 41.0});

  auto line_of = [&](const std::string& name, const std::string& text, bool speed = false) {
    test::write_file(dir / name, text);
    try {
      if (speed)
        read_speed_log(dir / name);
      else
        read_torque_log(dir / name);
    } catch (const InputError& e) {
      CHECK(e.path() == (dir / name).string());
      return e.position();
    }
    return std::uint64_t{9999};
  };
  CHECK(line_of("nan.csv", "time_s,torque_Nm\n0,1\n1,abc\n") == 3);
  CHECK(line_of("back.csv", "time_s,torque_Nm\n0,1\n1,2\n0.5,3\n") == 4);
  CHECK(line_of("inf.csv", "time_s,torque_Nm\n0,1\n1,inf\n") == 3);
  CHECK(line_of("nohead.csv", "0,1\n1,2\n") == 1);
  CHECK(line_of("nocol.csv", "time_s,force\n0,1\n1,2\n") == 1);
  CHECK(line_of("fields.csv", "time_s,torque_Nm\n0,1\n1\n") == 3);
  CHECK(line_of("neg.csv", "time_s,speed_rpm\n0,1\n1,-2\n", true) == 3);
  CHECK_THROWS_AS(read_torque_log(dir / "missing.csv"), IoError);

  // Less than one whole revolution.
  TimeSeries shortlog;
  shortlog.t_s = {0.0, 0.5};
  shortlog.value = {1.0, 1.0};
  CHECK_THROWS_AS(measured_power(shortlog, Signal::of(60.0), Signal::of(0.0)), Error);
  // A speed log that does not cover the torque log.
  TimeSeries speed;
  speed.t_s = {0.0, 0.2};
  speed.value = {60.0, 60.0};
  TimeSeries longlog;
  longlog.t_s = {0.0, 2.0};
  longlog.value = {1.0, 1.0};
  CHECK_THROWS_AS(measured_power(longlog, Signal::of(speed), Signal::of(0.0)), Error);
  CHECK_THROWS_AS(measured_power(longlog, Signal::of(-5.0), Signal::of(0.0)), OptionError);
}
