// peptflow_bench_load - a long recording through the reconstruction in bounded memory.
//
//   peptflow_bench_load [--lors N] [--threads T] [--sim-threads S] [--chunk ROWS]
//                       [--sample-size K] [--method birmingham|robust] [--generate-only]
//
// The LoRs come from the sim module's streaming simulator (one tracer on a 60 mm circle
// at 1 rev/s, standard camera at 10^5 LoRs/s, 10 % scattered, 10 % random), wrapped as an
// io::LorReader: generated on the fly, never stored, so N can be 10^9 (2.8 h of camera
// time). The locations go to a writer that keeps only a count and a checksum. Prints, at
// every tenth of the run, the LoRs done, wall and CPU seconds and the resident memory now,
// then one summary row: time, LoRs/s and peak RSS (getrusage). --generate-only times the
// simulator alone (the generator's share of the cost).
#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>

#include "peptflow/core/parallel.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/reconstruct/stream.hpp"
#include "peptflow/sim/simulator.hpp"

using namespace peptflow;

namespace {

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // kB on Linux
}
double rss_now_mb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1 << 20);
}

using Clock = std::chrono::steady_clock;

/// The simulator as a LoR reader; prints a progress row every tenth of `total`.
class SimulatorReader final : public io::LorReader {
 public:
  SimulatorReader(sim::Simulator& sim, std::uint64_t total) : sim_(sim), total_(total) {
    info_.separation_mm = sim.options().camera.separation_mm;
    info_.columns.assign(LorBatch::column_names.begin(), LorBatch::column_names.end());
  }
  const io::SourceInfo& info() const noexcept override { return info_; }
  bool next(LorBatch& out, std::size_t max_rows) override {
    const bool more = sim_.next(out, max_rows);
    done_ += out.size();
    while (done_ >= next_report_ && next_report_ <= total_) {
      const double wall = std::chrono::duration<double>(Clock::now() - start_).count();
      fmt::print("{:>14} {:>10.1f} {:>10.1f} {:>12.3g} {:>12.1f}\n", done_, wall, cpu_seconds(),
                 wall > 0 ? static_cast<double>(done_) / wall : 0.0, rss_now_mb());
      std::fflush(stdout);
      next_report_ += std::max<std::uint64_t>(1, total_ / 10);
    }
    return more;
  }

 private:
  sim::Simulator& sim_;
  std::uint64_t total_;
  std::uint64_t done_ = 0;
  std::uint64_t next_report_ = 0;
  Clock::time_point start_ = Clock::now();
  io::SourceInfo info_;
};

/// Keeps only the number of locations and a checksum of their coordinates.
class CountingWriter final : public io::LocationWriter {
 public:
  void write(const LocationBatch& b) override {
    rows += b.size();
    for (std::size_t i = 0; i < b.size(); ++i) checksum += b(i, 1) + b(i, 2) + b(i, 3);
  }
  void set_attribute(const std::string&, const std::string&) override {}
  void commit() override {}
  std::uint64_t rows = 0;
  double checksum = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t lors = 10'000'000;
  std::size_t threads = 0, chunk = 1 << 16, sample = 200;
  unsigned sim_threads = 0;
  std::string method = "birmingham";
  bool generate_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "peptflow_bench_load: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--lors")
      lors = static_cast<std::uint64_t>(std::stod(value()));
    else if (a == "--threads")
      threads = std::stoul(value());
    else if (a == "--sim-threads")
      sim_threads = static_cast<unsigned>(std::stoul(value()));
    else if (a == "--chunk")
      chunk = std::stoul(value());
    else if (a == "--sample-size")
      sample = std::stoul(value());
    else if (a == "--method")
      method = value();
    else if (a == "--generate-only")
      generate_only = true;
    else {
      std::fprintf(stderr,
                   "usage: peptflow_bench_load [--lors N] [--threads T] [--sim-threads S] "
                   "[--chunk ROWS] [--sample-size K] [--method M] [--generate-only]\n");
      return 2;
    }
  }
  const auto cores = static_cast<unsigned>(available_cores());
  if (sim_threads == 0) sim_threads = cores;
  try {
    sim::SimulationOptions so;
    so.camera.lor_rate_per_s = 1e5;
    so.max_lors = lors;
    so.seed = 1;
    so.threads = sim_threads;
    sim::Scene scene{{sim::Tracer{sim::Circle{}}}};
    sim::Simulator simulator(scene, so);
    SimulatorReader reader(simulator, lors);

    reconstruct::BirminghamOptions o;
    o.method = reconstruct::method_from_string(method, "--method");
    o.sample_size = sample;
    o.threads = threads;
    o.chunk_rows = chunk;
    fmt::print(
        "peptflow_bench_load: {} LoRs, {} ({} reconstruction threads, {} simulator threads, "
        "chunk {}, sample {}), {} cores\n",
        lors, generate_only ? "generate only" : method, threads == 0 ? cores : threads, sim_threads,
        chunk, sample, cores);
    fmt::print("{:>14} {:>10} {:>10} {:>12} {:>12}\n", "LoRs", "wall s", "CPU s", "LoRs/s",
               "RSS MB");
    const auto t0 = Clock::now();
    const double c0 = cpu_seconds();
    CountingWriter writer;
    std::uint64_t read = 0, samples = 0;
    if (generate_only) {
      LorBatch b;
      while (reader.next(b, chunk)) read += b.size();
    } else {
      const reconstruct::ReconstructSummary s = reconstruct::reconstruct_stream(reader, writer, o);
      read = s.lors_read;
      samples = s.samples;
    }
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const double cpu = cpu_seconds() - c0;
    fmt::print("\n| LoRs | mode | wall s | CPU s | LoRs/s (wall) | locations | peak RSS MB |\n");
    fmt::print("|---|---|---|---|---|---|---|\n");
    fmt::print("| {} | {} | {:.1f} | {:.1f} | {:.3g} | {} | {:.0f} |\n", read,
               generate_only ? "generate" : method, wall, cpu, static_cast<double>(read) / wall,
               writer.rows, peak_rss_mb());
    if (!generate_only) fmt::print("samples {}, checksum {:.6e}\n", samples, writer.checksum);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peptflow_bench_load: %s\n", e.what());
    return 1;
  }
  return 0;
}
