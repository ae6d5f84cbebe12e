// peptflow_bench_track: tracking speed (filter -> link -> velocities), in memory and as a
// whole `peptflow track` process, on synthetic location streams:
//   - 1 tracer: a 60 mm circle at 1 rev/s, a location every ms (what a single-tracer
//     reconstruction gives), sigma 0.5 mm, 2 % missing, 3 % spurious locations uniform in a
//     200 mm box;
//   - 3 tracers: three such circles whose centres are 40 mm apart (the paths cross), at 1,
//     1.3 and 0.8 rev/s, one location per tracer per 1 ms sample (times jittered by 0.05 ms,
//     --frame-ms 0.5), the same noise, misses and spurious locations.
// In memory: each stage timed on its own in CPU time (best of --repeat), M locations/s of the
// stage's input and of the whole chain, and a hash of the output (every value bit for bit) so that
// a build of this program against an older libpeptflow.a (peptflow_bench_track_baseline) shows
// whether results changed. With --cli (and --baseline OLD_PEPTFLOW): the whole process `peptflow
// track IN.h5 -o OUT.h5 --tracers K [--frame-ms 0.5]`, wall and CPU time (median of --repeat runs,
// binaries interleaved), and whether both binaries wrote the same rows.
//
//   peptflow_bench_track [--locations 1000000] [--tracers 1,3] [--repeat 3]
//       [--cli build/apps/peptflow/peptflow [--baseline OLD]] [--dir /tmp/peptflow-bench-track]
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "list.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/track/track.hpp"
#include "spawn.hpp"

namespace {

namespace fs = std::filesystem;
using peptflow::LocationBatch;

/// `n` locations of `tracers` tracers (the scenes in the header comment), in time order.
LocationBatch scene(std::size_t n, int tracers) {
  std::mt19937_64 rng(20261222);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double cx[3] = {0.0, 40.0, 20.0}, cy[3] = {0.0, 0.0, 34.6}, rev[3] = {1.0, 1.3, 0.8};
  LocationBatch b;
  b.resize(n);
  std::size_t i = 0;
  for (std::size_t sample = 0; i < n; ++sample) {
    const double t0 = static_cast<double>(sample);
    for (int k = 0; k < tracers && i < n; ++k) {
      const double r = u(rng);
      if (r < 0.02) continue;  // missed
      auto row = b.row(i++);
      row[0] = t0 + (tracers > 1 ? 0.05 * u(rng) : 0.0);
      if (r < 0.05) {  // spurious
        for (int c = 0; c < 3; ++c) row[1 + c] = 200.0 * u(rng) - 100.0;
      } else {
        const double phase = 2.0 * std::numbers::pi * rev[k] * row[0] * 1e-3 + k;
        row[1] = cx[k] + 60.0 * std::cos(phase) + noise(rng);
        row[2] = cy[k] + 60.0 * std::sin(phase) + noise(rng);
        row[3] = 10.0 * k + noise(rng);
      }
      row[4] = 1.0 + 0.2 * u(rng);
      row[5] = 100.0;
    }
  }
  return b;
}

peptflow::track::TrackOptions options(int tracers) {
  peptflow::track::TrackOptions o;
  o.link.expected_tracers = tracers;
  if (tracers > 1) o.link.frame_ms = 0.5;
  return o;
}

/// FNV-1a over every value's bits (core and extra columns) and the extras' names.
std::uint64_t hash(const LocationBatch& b) {
  std::uint64_t h = 1469598103934665603ull;
  const auto mix = [&](const void* p, std::size_t len) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t k = 0; k < len; ++k) h = (h ^ c[k]) * 1099511628211ull;
  };
  mix(b.data(), b.size() * LocationBatch::kCoreColumns * sizeof(double));
  for (const auto& e : b.extras()) {
    mix(e.name.data(), e.name.size());
    mix(e.values.data(), e.values.size() * sizeof(double));
  }
  return h;
}

/// CPU seconds of this process (user + system: page faults count; the machine is shared,
/// so wall time would measure the other users).
double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void in_memory(std::size_t n, int tracers, int repeat) {
  const LocationBatch in = scene(n, tracers);
  const auto o = options(tracers);
  double best[4] = {1e30, 1e30, 1e30, 1e30};
  std::uint64_t h = 0;
  std::size_t rows[3] = {0, 0, 0};
  std::string brief;
  for (int r = 0; r < repeat; ++r) {
    double start = cpu_now();
    const auto f = peptflow::track::filter_locations(in, o.filter);
    const double tf = cpu_now() - start;
    start = cpu_now();
    const auto l = peptflow::track::link_trajectories(f.locations, o.link);
    const double tl = cpu_now() - start;
    start = cpu_now();
    const auto v = peptflow::track::compute_velocities(l.locations, o.velocity);
    const double tv = cpu_now() - start;
    start = cpu_now();
    const auto whole = peptflow::track::track(in, o);
    const double tw = cpu_now() - start;
    best[0] = std::min(best[0], tf);
    best[1] = std::min(best[1], tl);
    best[2] = std::min(best[2], tv);
    best[3] = std::min(best[3], tw);
    h = hash(whole.trajectories);
    rows[0] = in.size();
    rows[1] = f.locations.size();
    rows[2] = l.locations.size();
    brief = whole.link.brief();
  }
  const char* names[4] = {"filter", "link", "velocity", "track()"};
  const std::size_t inputs[4] = {rows[0], rows[1], rows[2], rows[0]};
  for (int k = 0; k < 4; ++k)
    fmt::print("| {:>7} | {:>9} | {:<8} | {:>9.1f} | {:>8.2f} | {:016x} |\n", tracers, n, names[k],
               1e3 * best[k], static_cast<double>(inputs[k]) / best[k] / 1e6, k == 3 ? h : 0);
  fmt::print("  ({} tracers) link: {}\n", tracers, brief);
}

void whole_process(const std::string& cli, const std::string& baseline, const fs::path& dir,
                   std::size_t n, int tracers, int repeat) {
  fs::create_directories(dir);
  const fs::path in = dir / fmt::format("track-{}-{}.h5", tracers, n);
  if (!fs::exists(in)) {
    // Files hold rows in time order (the jittered times of 3 tracers are not): sorted.
    const LocationBatch all = scene(n, tracers);
    std::vector<std::size_t> order(all.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return all(a, 0) < all(b, 0); });
    LocationBatch sorted;
    sorted.resize(all.size());
    for (std::size_t i = 0; i < order.size(); ++i)
      std::copy(all.row(order[i]).begin(), all.row(order[i]).end(), sorted.row(i).begin());
    auto w = peptflow::io::create_location_writer(in);
    w->write(sorted);
    w->commit();
  }
  std::vector<std::pair<std::string, std::string>> bins{{"new", cli}};
  if (!baseline.empty()) bins.insert(bins.begin(), {"baseline", baseline});
  std::vector<std::vector<double>> wall(bins.size()), cpu(bins.size());
  std::vector<fs::path> outs;
  for (const auto& b : bins) outs.push_back(dir / fmt::format("out-{}.h5", b.first));
  for (int r = 0; r < repeat; ++r)
    for (std::size_t b = 0; b < bins.size(); ++b) {
      std::vector<std::string> argv{
          bins[b].second,         "track", in.string(), "-o", outs[b].string(), "--tracers",
          std::to_string(tracers)};
      if (tracers > 1) argv.insert(argv.end(), {"--frame-ms", "0.5"});
      const auto t = peptflow::bench::run_child(argv);
      wall[b].push_back(t.wall);
      cpu[b].push_back(t.cpu);
    }
  std::string same = "-";
  if (bins.size() > 1) {
    const auto x = peptflow::io::read_all_locations({outs[0]});
    const auto y = peptflow::io::read_all_locations({outs[1]});
    same = hash(x) == hash(y) ? "yes" : "NO";
  }
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const double w = peptflow::bench::median(wall[b]), c = peptflow::bench::median(cpu[b]);
    fmt::print("| {:>7} | {:>9} | {:<8} | {:>9.1f} | {:>9.1f} | {:>8.2f} | {:>8.2f} | {:<4} |\n",
               tracers, n, bins[b].first, 1e3 * w, 1e3 * c, static_cast<double>(n) / w / 1e6,
               static_cast<double>(n) / c / 1e6, b + 1 == bins.size() ? same : "");
  }
  if (bins.size() > 1)
    fmt::print(
        "| {:>7} | {:>9} | old/new  | {:>8.2f}x | {:>8.2f}x |          |          |      |\n",
        tracers, n, peptflow::bench::median(wall[0]) / peptflow::bench::median(wall[1]),
        peptflow::bench::median(cpu[0]) / peptflow::bench::median(cpu[1]));
}

}  // namespace

int main(int argc, char** argv) try {
  std::vector<std::string> locations{"1000000"}, tracers{"1", "3"};
  std::string cli, baseline;
  fs::path dir = "/tmp/peptflow-bench-track";
  int repeat = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw peptflow::Error(fmt::format("{} needs a value", a));
      return argv[++i];
    };
    if (a == "--locations")
      locations = peptflow::bench::split_list(value());
    else if (a == "--tracers")
      tracers = peptflow::bench::split_list(value());
    else if (a == "--repeat")
      repeat = std::stoi(value());
    else if (a == "--cli")
      cli = value();
    else if (a == "--baseline")
      baseline = value();
    else if (a == "--dir")
      dir = value();
    else
      throw peptflow::Error(fmt::format("unknown option {}", a));
  }
  if (repeat < 1) throw peptflow::Error("--repeat must be at least 1");
  fmt::print("peptflow_bench_track: in memory, best of {} runs\n\n", repeat);
  fmt::print(
      "| tracers | locations | stage    |    CPU ms | M loc/s  | output hash      |\n"
      "|---------|-----------|----------|-----------|----------|------------------|\n");
  for (const auto& nl : locations)
    for (const auto& k : tracers) in_memory(std::stoull(nl), std::stoi(k), repeat);
  if (!cli.empty()) {
    fmt::print(
        "\nwhole process `peptflow track IN.h5 -o OUT.h5 --tracers K`, median of {} runs\n\n"
        "| tracers | locations | binary   |   wall ms |    CPU ms | M loc/s  | M/CPU-s  | same |\n"
        "|---------|-----------|----------|-----------|-----------|----------|----------|------|\n",
        repeat);
    for (const auto& nl : locations)
      for (const auto& k : tracers)
        whole_process(cli, baseline, dir, std::stoull(nl), std::stoi(k), repeat);
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "peptflow_bench_track: %s\n", e.what());
  return 1;
}
