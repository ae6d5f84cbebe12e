// peptflow_bench_process: whole-process `peptflow reconstruct` runs on files of the standard
// scene (a tracer on a 60 mm circle at 1 rev/s, 20 % corrupt LoRs, sigma 4 mm, samples of
// 200, fopt 0.5), timed from outside as a user runs them: wall time and the child's CPU time
// (user + system, from wait4). Prints one table row per (input, LoRs, threads, binary): the
// median of --repeat runs, the runs of the binaries interleaved so that they see the same
// machine load; with --baseline, a ratio row (baseline / new) and whether both binaries wrote
// the same locations (read back and compared value by value).
//
// The input files are written once into --dir (HDF5 without extra columns; CSV
// comma-separated with four decimals, about 62 bytes a row) and then read from the page
// cache: this measures peptflow, not the disk. For one-core figures run the whole program
// under `taskset -c 1` (children inherit the CPU mask).
//
//   peptflow_bench_process --cli build/apps/peptflow/peptflow [--baseline OLD_PEPTFLOW]
//       [--lors 100000,5000000] [--formats h5,csv] [--threads 1,0] [--repeat 3]
//       [--dir /tmp/peptflow-bench] [--method birmingham]
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "list.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/sim/simulator.hpp"
#include "spawn.hpp"

namespace {

namespace fs = std::filesystem;

/// The standard scene's LoRs (exactly 20 % corrupt: half scattered, half random).
peptflow::LorBatch simulate(std::size_t lors) {
  peptflow::sim::Scene scene;
  scene.tracers.push_back(peptflow::sim::Tracer{peptflow::sim::Circle{}, 1.0});
  peptflow::sim::SimulationOptions o;
  o.camera.rate_model = peptflow::sim::RateModel::constant;
  o.camera.scatter_fraction = 0.1;
  o.camera.random_fraction = 0.1;
  o.seed = 17;
  o.max_lors = lors;
  o.threads = 2;
  peptflow::sim::Simulator s(scene, o);
  peptflow::LorBatch all, chunk;
  all.reserve(lors);
  while (s.next(chunk, 1 << 16)) {
    chunk.extras().clear();
    all.append(chunk);
  }
  return all;
}

void write_csv(const peptflow::LorBatch& lors, const fs::path& path) {
  std::string text = "t,x1,y1,z1,x2,y2,z2\n";
  for (std::size_t i = 0; i < lors.size(); ++i) {
    const auto r = lors.row(i);
    fmt::format_to(std::back_inserter(text), "{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n",
                   r[0], r[1], r[2], r[3], r[4], r[5], r[6]);
  }
  const fs::path tmp = path.string() + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f || std::fwrite(text.data(), 1, text.size(), f) != text.size() || std::fclose(f) != 0)
    throw peptflow::IoError("write", tmp.string(), "fwrite failed");
  fs::rename(tmp, path);
}

/// The input file of `lors` LoRs in `format` (h5 or csv), written if missing.
fs::path input_file(const fs::path& dir, std::size_t lors, const std::string& format) {
  const fs::path path = dir / fmt::format("standard-{}.{}", lors, format);
  if (fs::exists(path)) return path;
  const peptflow::LorBatch data = simulate(lors);
  if (format == "csv") {
    write_csv(data, path);
  } else {
    auto w = peptflow::io::create_lor_writer(path);
    w->write(data);
    w->commit();
  }
  return path;
}

bool same_locations(const fs::path& a, const fs::path& b) {
  const auto x = peptflow::io::read_all_locations({a});
  const auto y = peptflow::io::read_all_locations({b});
  return x.size() == y.size() && x.storage() == y.storage();
}

struct Settings {
  std::string cli, baseline, method = "birmingham";
  std::vector<std::string> lors{"100000", "5000000"}, formats{"h5", "csv"}, threads{"1", "0"};
  int repeat = 3;
  fs::path dir = "/tmp/peptflow-bench-process";
};

Settings parse(int argc, char** argv) {
  Settings s;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw peptflow::Error(fmt::format("{} needs a value", a));
      return argv[++i];
    };
    if (a == "--cli")
      s.cli = value();
    else if (a == "--baseline")
      s.baseline = value();
    else if (a == "--lors")
      s.lors = peptflow::bench::split_list(value());
    else if (a == "--formats")
      s.formats = peptflow::bench::split_list(value());
    else if (a == "--threads")
      s.threads = peptflow::bench::split_list(value());
    else if (a == "--repeat")
      s.repeat = std::stoi(value());
    else if (a == "--dir")
      s.dir = value();
    else if (a == "--method")
      s.method = value();
    else
      throw peptflow::Error(fmt::format("unknown option {}", a));
  }
  if (s.cli.empty()) throw peptflow::Error("--cli PATH (the peptflow binary) is required");
  if (s.repeat < 1) throw peptflow::Error("--repeat must be at least 1");
  return s;
}

void print_row(const std::string& format, std::size_t n, const std::string& threads,
               const std::string& binary, double wall, double cpu, const std::string& same) {
  fmt::print(
      "| {:<4} | {:>9} | {:>7} | {:<8} | {:>9.1f} | {:>9.1f} | {:>9.2f} | {:>10.2f} | {:<5} |\n",
      format, n, threads, binary, 1e3 * wall, 1e3 * cpu, static_cast<double>(n) / wall / 1e6,
      static_cast<double>(n) / cpu / 1e6, same);
}

}  // namespace

int main(int argc, char** argv) try {
  const Settings s = parse(argc, argv);
  fs::create_directories(s.dir);
  std::vector<std::pair<std::string, std::string>> binaries{{"new", s.cli}};
  if (!s.baseline.empty()) binaries.insert(binaries.begin(), {"baseline", s.baseline});
  fmt::print(
      "peptflow_bench_process: whole-process `peptflow reconstruct IN -o OUT.h5 --method {}`, "
      "standard scene, median of {} runs (binaries interleaved); CPU = user + system of the "
      "child\n\n",
      s.method, s.repeat);
  fmt::print(
      "| in   |      LoRs | threads | binary   |   wall ms |    CPU ms | M LoRs/s  | M LoRs/CPU-s "
      "| "
      "same  |\n|------|-----------|---------|----------|-----------|-----------|-----------|----"
      "--------|-------|\n");
  for (const std::string& format : s.formats)
    for (const std::string& lors : s.lors) {
      const std::size_t n = std::stoull(lors);
      const fs::path in = input_file(s.dir, n, format);
      for (const std::string& threads : s.threads) {
        std::vector<std::vector<double>> wall(binaries.size()), cpu(binaries.size());
        std::vector<fs::path> outs;
        for (std::size_t b = 0; b < binaries.size(); ++b)
          outs.push_back(s.dir / fmt::format("out-{}.h5", binaries[b].first));
        for (int k = 0; k < s.repeat; ++k)
          for (std::size_t b = 0; b < binaries.size(); ++b) {
            const peptflow::bench::Timing t = peptflow::bench::run_child(
                {binaries[b].second, "reconstruct", in.string(), "-o", outs[b].string(), "--method",
                 s.method, "--threads", threads});
            wall[b].push_back(t.wall);
            cpu[b].push_back(t.cpu);
          }
        const std::string same =
            binaries.size() > 1 ? (same_locations(outs[0], outs[1]) ? "yes" : "NO") : "-";
        for (std::size_t b = 0; b < binaries.size(); ++b)
          print_row(format, n, threads, binaries[b].first, peptflow::bench::median(wall[b]),
                    peptflow::bench::median(cpu[b]), b + 1 == binaries.size() ? same : "");
        if (binaries.size() > 1)
          fmt::print(
              "| {:<4} | {:>9} | {:>7} | {:<8} | {:>8.2f}x | {:>8.2f}x |           |       "
              "     |       |\n",
              format, n, threads, "old/new",
              peptflow::bench::median(wall[0]) / peptflow::bench::median(wall[1]),
              peptflow::bench::median(cpu[0]) / peptflow::bench::median(cpu[1]));
        std::fflush(stdout);
      }
    }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "peptflow_bench_process: %s\n", e.what());
  return 1;
}
