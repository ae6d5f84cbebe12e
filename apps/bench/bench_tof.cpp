// peptflow_bench_tof - at what timing resolution does time of flight help?
//
//   peptflow_bench_tof [--lors N] [--fwhm-ps 0,10,...] [--sample-size N] [--methods LIST]
//                      [--z MM]
//
// Simulates the standard camera (two faces 600 x 500 mm, 600 mm apart, blur sigma 4 mm,
// 10 % scattered and 10 % random LoRs) looking at a static tracer at (300, 250, Z), gives
// the LoRs time of flight of each coincidence timing resolution (FWHM, ps; sim/tof.hpp),
// reconstructs them with the Birmingham and robust methods with that resolution
// (BirminghamOptions::tof_fwhm_ps) and prints the RMS error along each axis against the
// truth, and the 3-D error relative to the same LoRs without time of flight.
#include <fmt/format.h>

#include <cmath>
#include <string>

#include "list.hpp"
#include "peptflow/core/tof.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
#include "peptflow/sim/simulator.hpp"
#include "peptflow/sim/tof.hpp"

using namespace peptflow;

namespace {

struct Errors {
  double x = 0, y = 0, z = 0, r = 0;
  std::size_t locations = 0;
};

Errors rms(const LocationBatch& loc, const Eigen::Vector3d& at) {
  Errors e;
  for (std::size_t i = 0; i < loc.size(); ++i) {
    e.x += std::pow(loc(i, 1) - at.x(), 2);
    e.y += std::pow(loc(i, 2) - at.y(), 2);
    e.z += std::pow(loc(i, 3) - at.z(), 2);
  }
  const double n = static_cast<double>(loc.size());
  e.r = std::sqrt((e.x + e.y + e.z) / n);
  e.x = std::sqrt(e.x / n);
  e.y = std::sqrt(e.y / n);
  e.z = std::sqrt(e.z / n);
  e.locations = loc.size();
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t lors_n = 200000, sample_size = 200;
  std::string fwhm_list = "0,10,20,30,50,100,200,300,500,1000", methods = "birmingham,robust";
  double z = 300;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      fmt::print(stderr,
                 "usage: peptflow_bench_tof [--lors N] [--fwhm-ps LIST] [--sample-size N] "
                 "[--methods LIST] [--z MM]\n");
      return 2;
    }
    const std::string v = argv[++i];
    if (a == "--lors")
      lors_n = static_cast<std::size_t>(std::stod(v));
    else if (a == "--fwhm-ps")
      fwhm_list = v;
    else if (a == "--sample-size")
      sample_size = std::stoul(v);
    else if (a == "--methods")
      methods = v;
    else if (a == "--z")
      z = std::stod(v);
    else {
      fmt::print(stderr, "unknown option {}\n", a);
      return 2;
    }
  }
  const Eigen::Vector3d at{300, 250, z};
  sim::Scene scene;
  scene.tracers.push_back({sim::StaticPoint{at}, 1.0});
  sim::SimulationOptions so;
  so.max_lors = lors_n;
  so.seed = 11;
  sim::Simulator simulator(scene, so);
  LorBatch lors, chunk;
  while (simulator.next(chunk, 1 << 16)) lors.append(chunk);
  fmt::print(
      "peptflow_bench_tof: {} LoRs of a static tracer at ({}, {}, {}) mm, standard camera "
      "(blur sigma 4 mm, 20 % corrupt), samples of {}\n\n",
      lors.size(), at.x(), at.y(), at.z(), sample_size);
  fmt::print(
      "| method | FWHM ps | sigma along LoR mm | locations | RMS x mm | RMS y mm | RMS z mm "
      "| RMS 3-D mm | 3-D / no ToF |\n");
  fmt::print("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const std::string& m : bench::split_list(methods)) {
    reconstruct::BirminghamOptions o;
    o.method = reconstruct::method_from_string(m);
    o.sample_size = sample_size;
    const Errors none = rms(reconstruct::birmingham(lors, o), at);
    for (const std::string& f : bench::split_list(fwhm_list)) {
      const double fwhm = std::stod(f);
      Errors e = none;
      if (fwhm > 0) {
        sim::TofOptions to;
        to.fwhm_ps = fwhm;
        sim::add_time_of_flight(lors, scene, to, 0);
        o.tof_fwhm_ps = fwhm;
        e = rms(reconstruct::birmingham(lors, lors.find_extra(kTofColumn)->values, o), at);
      }
      const double sigma_s = 0.5 * kLightMmPerMs * fwhm * kMsPerPs / 2.3548200450309493;
      fmt::print("| {} | {} | {} | {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.2f} |\n", m,
                 fwhm > 0 ? f : "no ToF", fwhm > 0 ? fmt::format("{:.1f}", sigma_s) : "",
                 e.locations, e.x, e.y, e.z, e.r, e.r / none.r);
      std::fflush(stdout);
    }
  }
  return 0;
}
