// peptflow_bench_python_overhead: the C++ side of scripts/bench-python.sh.
//
// Simulates the standard scene of docs/reconstruction.md (one tracer on a 60 mm circle at 1 rev/s,
// the default camera: blur sigma 4 mm, 20 % corrupt LoRs, seed S) and times the Birmingham
// reconstruction of all N LoRs in memory (reconstruct::birmingham on a LorView, the call the
// Python module makes), R times. Prints a table and one machine-readable line:
//   seconds: t1 t2 ... tR
//   checksum: <sum of x over the locations>   (the Python side must match it: same work)
#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <string>

#include "peptflow/reconstruct/birmingham.hpp"
#include "peptflow/sim/simulator.hpp"

int main(int argc, char** argv) {
  using namespace peptflow;
  std::uint64_t lors = 10'000'000, seed = 1;
  std::size_t threads = 2, repeat = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const auto v = std::strtoull(argv[i + 1], nullptr, 10);
    if (a == "--lors")
      lors = v;
    else if (a == "--seed")
      seed = v;
    else if (a == "--threads")
      threads = v;
    else if (a == "--repeat")
      repeat = v;
    else {
      fmt::print(stderr, "usage: {} [--lors N] [--seed S] [--threads T] [--repeat R]\n", argv[0]);
      return 2;
    }
  }
  sim::Scene scene;
  scene.tracers.push_back(sim::parse_tracer("circle centre=300,250,300 radius=60 rev_per_s=1"));
  sim::SimulationOptions so;
  so.seed = seed;
  so.max_lors = lors;
  so.threads = static_cast<unsigned>(threads);
  sim::Simulator simulator(scene, so);
  LorBatch all, chunk;
  all.reserve(lors);
  while (simulator.next(chunk, 1 << 18)) all.append(chunk);

  reconstruct::BirminghamOptions o;
  o.threads = threads;
  fmt::print("{:>6} {:>12} {:>12} {:>14}\n", "run", "LoRs", "seconds", "LoRs/s");
  std::string seconds;
  double checksum = 0.0;
  for (std::size_t r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const LocationBatch loc = reconstruct::birmingham(LorView(all), o);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    checksum = 0.0;
    for (std::size_t i = 0; i < loc.size(); ++i) checksum += loc(i, LocationBatch::x);
    fmt::print("{:>6} {:>12} {:>12.4f} {:>14.4g}\n", r + 1, all.size(), s,
               static_cast<double>(all.size()) / s);
    seconds += fmt::format(" {}", s);
  }
  fmt::print("seconds:{}\nchecksum: {}\n", seconds, checksum);
  return 0;
}
