// peptflow_bench_sim: simulator speed against the thread count, in one run.
//
// For each camera (the standard faces scene and the HR++ ring, a tracer on a 60 mm circle
// at 1 rev/s about the centre of the field of view, geometric rate model, 10 % scattered,
// 10 % random) the same --lors LoRs are generated with each thread count of --threads, in
// turn, --rounds times (interleaved, so every count sees the same machine load). Per run:
// wall time, the CPU time of the whole process and of the calling thread (the hand-out),
// and a hash of every byte handed out, which must be the same for every thread count.
// The table gives the best wall time of the rounds and the CPU times of that run, and the
// header and footer the load average (/proc/loadavg) before and after: the wall speed-up
// means something only on a quiet machine (load below about 1.5 on two cores). Under load
// the threads seldom run at the same time, so the CPU totals hide what running at once
// costs (cache lines moving between cores): measure the CPU growth on a quiet machine too.
//
//   peptflow_bench_sim [--lors 4000000] [--threads 1,2] [--rounds 3] [--cameras faces,ring]
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "list.hpp"
#include "peptflow/core/batch.hpp"
#include "peptflow/core/parallel.hpp"
#include "peptflow/sim/simulator.hpp"

namespace {

using namespace peptflow;

double clock_seconds(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Run {
  double wall = 0, cpu = 0, main_cpu = 0;
  std::uint64_t hash = 0, lors = 0;
};

/// One step of the hash: multiply-xor of a 64-bit word into a lane.
std::uint64_t step(std::uint64_t h, std::uint64_t w) {
  h = (h ^ w) * 0x9E3779B97F4A7C15ULL;
  return h ^ (h >> 29);
}

/// A hash of every bit of a batch's rows and origin column: four lanes (word i goes to
/// lane i % 4) folded at the end, so the multiplies do not wait on each other and the hash
/// stays cheap next to the simulation (a single chain cost a tenth of a faces run, all of
/// it on the calling thread, whose CPU time is meant to be the hand-out's).
void mix(std::uint64_t& h, const std::vector<double>& v) {
  std::uint64_t lane[4] = {h, h + 1, h + 2, h + 3};
  auto word = [&v](std::size_t i) {
    std::uint64_t w;
    std::memcpy(&w, &v[i], sizeof w);
    return w;
  };
  std::size_t i = 0;
  for (; i + 4 <= v.size(); i += 4)
    for (std::size_t k = 0; k < 4; ++k) lane[k] = step(lane[k], word(i + k));
  for (; i < v.size(); ++i) lane[0] = step(lane[0], word(i));
  for (const std::uint64_t l : lane) h = step(h, l);
}

Run run(sim::CameraGeometry geometry, std::uint64_t lors, unsigned threads) {
  sim::SimulationOptions o;
  o.camera.geometry = geometry;
  o.max_lors = lors;
  o.threads = threads;
  sim::Scene scene;
  scene.tracers.push_back(sim::Tracer{sim::Circle{o.camera.centre()}, 1.0});
  Run r;
  r.hash = 0xCBF29CE484222325ULL;
  const double c0 = clock_seconds(CLOCK_PROCESS_CPUTIME_ID);
  const double m0 = clock_seconds(CLOCK_THREAD_CPUTIME_ID);
  const auto t0 = std::chrono::steady_clock::now();
  {
    sim::Simulator s(scene, o);
    LorBatch batch;
    while (s.next(batch, 1 << 16)) {
      mix(r.hash, batch.storage());
      mix(r.hash, batch.extras()[0].values);
      r.lors += batch.size();
    }
  }  // the workers are joined here, inside the timing
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu = clock_seconds(CLOCK_PROCESS_CPUTIME_ID) - c0;
  r.main_cpu = clock_seconds(CLOCK_THREAD_CPUTIME_ID) - m0;
  return r;
}

/// The 1-, 5- and 15-minute load averages, as /proc/loadavg gives them ("?" without it).
std::string load_average() {
  std::FILE* f = std::fopen("/proc/loadavg", "r");
  if (!f) return "?";
  char text[128] = {};
  const std::size_t n = std::fread(text, 1, sizeof text - 1, f);
  std::fclose(f);
  std::string s(text, n);
  std::size_t end = 0;
  for (int field = 0; field < 3 && end != std::string::npos; ++field)
    end = s.find(' ', end + (field ? 1 : 0));
  return s.substr(0, end);
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t lors = 4'000'000;
  std::string thread_list = "1,2", cameras = "faces,ring";
  int rounds = 3;
  for (int i = 1; i < argc; ++i) {
    auto value = [&](const char* flag) -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "peptflow_bench_sim: %s needs a value\n", flag);
        std::exit(2);
      }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--lors"))
      lors = std::stoull(value("--lors"));
    else if (!std::strcmp(argv[i], "--threads"))
      thread_list = value("--threads");
    else if (!std::strcmp(argv[i], "--rounds"))
      rounds = std::stoi(value("--rounds"));
    else if (!std::strcmp(argv[i], "--cameras"))
      cameras = value("--cameras");
    else {
      std::fprintf(stderr,
                   "usage: peptflow_bench_sim [--lors N] [--threads 1,2] [--rounds R] "
                   "[--cameras faces,ring]\n");
      return 2;
    }
  }
  std::vector<unsigned> threads;
  for (const auto& t : peptflow::bench::split_list(thread_list))
    threads.push_back(static_cast<unsigned>(std::stoul(t)));
  fmt::print(
      "peptflow_bench_sim: {} LoRs per run, best wall of {} interleaved rounds; {} cores, load "
      "average {}\n\n",
      lors, rounds, available_cores(), load_average());
  fmt::print(
      "| camera | threads | wall s | CPU s | main-thread CPU s | M LoRs/s wall | M LoRs/CPU-s | "
      "wall speed-up | CPU / CPU(1st) | same rows |\n");
  fmt::print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
  int status = 0;
  for (const auto& name : peptflow::bench::split_list(cameras)) {
    const auto geometry = sim::camera_geometry_from_string(name.c_str(), "--cameras");
    std::vector<Run> best(threads.size());
    for (int k = 0; k < rounds; ++k)
      for (std::size_t j = 0; j < threads.size(); ++j) {
        const Run r = run(geometry, lors, threads[j]);
        if (k == 0 || r.wall < best[j].wall) best[j] = r;
      }
    for (std::size_t j = 0; j < threads.size(); ++j) {
      const Run& r = best[j];
      const bool same = r.hash == best[0].hash && r.lors == best[0].lors;
      if (!same) status = 1;
      fmt::print(
          "| {} | {} | {:.3f} | {:.3f} | {:.3f} | {:.2f} | {:.2f} | {:.2f}x | {:.2f} | {} |\n",
          name, threads[j], r.wall, r.cpu, r.main_cpu, static_cast<double>(r.lors) / r.wall / 1e6,
          static_cast<double>(r.lors) / r.cpu / 1e6, best[0].wall / r.wall, r.cpu / best[0].cpu,
          same ? "yes" : "NO");
      std::fflush(stdout);
    }
  }
  fmt::print("\nload average after: {}\n", load_average());
  return status;
}
