// peptflow_bench_io - read throughput and peak memory of the streaming readers.
//
//   peptflow_bench_io [--rows N] [--dir DIR] [--formats birmingham,csv,hdf5] [--chunk ROWS]
//
// Writes an N-LoR recording in each format into DIR (default: a scratch folder under /tmp,
// removed afterwards), then reads each file to the end in a fresh child process (so that
// the child's peak RSS is the reader's alone) and prints a table: format, file size,
// wall and CPU seconds, million LoRs/s by each, MB/s, peak RSS (CPU time is the steadier
// figure on a loaded machine). Files are read from the page cache (just
// written), which is what repeated analyses of one recording see.
#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "child_read.hpp"
#include "peptflow/core/parallel.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"

namespace fs = std::filesystem;
using namespace peptflow;

namespace {

/// A camera-like LoR stream: 0.1 mm resolution as the Birmingham files have, monotonic time.
void fill(LorBatch& b, std::size_t n, double& t, std::mt19937_64& rng, double separation) {
  std::uniform_real_distribution<double> xy(0.0, 600.0);
  std::exponential_distribution<double> gap(100.0);  // 100 LoRs per ms
  b.clear();
  auto q = [](double v) { return std::round(v * 10.0) / 10.0; };
  for (std::size_t i = 0; i < n; ++i) {
    t += gap(rng);
    b.push_back({q(t), q(xy(rng)), q(xy(rng)), 0.0, q(xy(rng)), q(xy(rng)), separation});
  }
}

void write_birmingham(const fs::path& path, std::size_t rows) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot create " + path.string());
  std::fprintf(f, "Synthetic benchmark recording\n\nSeparation=   600\nf(opt) : 0.5\n \n");
  std::mt19937_64 rng(1);
  LorBatch b;
  double t = 0;
  std::string buf;
  for (std::size_t done = 0; done < rows;) {
    const std::size_t n = std::min<std::size_t>(1 << 16, rows - done);
    fill(b, n, t, rng, 600);
    buf.clear();
    for (std::size_t i = 0; i < n; ++i)
      fmt::format_to(std::back_inserter(buf), "{:7.1f}\t{:.1f}\t{:.1f}\t{:.1f}\t{:.1f}\n", b(i, 0),
                     b(i, 1), b(i, 2), b(i, 4), b(i, 5));
    std::fwrite(buf.data(), 1, buf.size(), f);
    done += n;
  }
  std::fclose(f);
}

void write_with_writer(const fs::path& path, std::size_t rows) {
  io::WriteOptions opts;
  opts.separation_mm = 600;
  auto w = io::create_lor_writer(path, opts);
  std::mt19937_64 rng(1);
  LorBatch b;
  double t = 0;
  for (std::size_t done = 0; done < rows;) {
    const std::size_t n = std::min<std::size_t>(1 << 16, rows - done);
    fill(b, n, t, rng, 600);
    w->write(b);
    done += n;
  }
  w->commit();
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t rows = 10'000'000, chunk = 1 << 16;
  std::string dir_arg, formats = "birmingham,csv,hdf5";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_io: %s needs a value\n", name);
        std::exit(2);
      }
      return std::string(argv[++i]);
    };
    if (a == "--read") {
      const std::string path = value("--read");
      const std::size_t read_chunk = std::stoul(value("chunk"));
      return bench::read_child(path, read_chunk);
    }
    if (a == "--rows")
      rows = std::stoul(value("--rows"));
    else if (a == "--dir")
      dir_arg = value("--dir");
    else if (a == "--formats")
      formats = value("--formats");
    else if (a == "--chunk")
      chunk = std::stoul(value("--chunk"));
    else {
      std::fprintf(
          stderr,
          "usage: peptflow_bench_io [--rows N] [--dir DIR] [--formats LIST] [--chunk ROWS]\n");
      return 2;
    }
  }
  const fs::path dir =
      dir_arg.empty() ? fs::temp_directory_path() / fmt::format("peptflow-bench-io-{}", getpid())
                      : fs::path(dir_arg);
  fs::create_directories(dir);
  const std::string self = fs::read_symlink("/proc/self/exe").string();

  fmt::print("peptflow_bench_io: {} LoRs per file, chunk {} rows, {} hardware threads\n\n", rows,
             chunk, available_cores());
  fmt::print(
      "| format | file MB | wall s | CPU s | M LoRs/s (wall) | M LoRs/s (CPU) | MB/s (wall) | peak "
      "RSS MB |\n");
  fmt::print("|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const std::string& format : bench::split_list(formats)) {
    fs::path path;
    try {
      if (format == "birmingham") {
        path = dir / "bench_birmingham.txt";
        write_birmingham(path, rows);
      } else if (format == "csv") {
        path = dir / "bench.csv";
        write_with_writer(path, rows);
      } else if (format == "hdf5") {
        path = dir / "bench.h5";
        write_with_writer(path, rows);
      } else {
        fmt::print(stderr, "unknown format {}\n", format);
        return 2;
      }
    } catch (const std::exception& e) {
      fmt::print("| {} | could not write: {} |\n", format, e.what());
      continue;
    }
    const double mb = static_cast<double>(fs::file_size(path)) / 1e6;
    int status = 0;
    const auto r = bench::read_in_child(self, path, chunk, status);
    if (!r || r->rows != rows) {
      fmt::print("| {} | {:.0f} | read failed (status {}, rows {}) |\n", format, mb, status,
                 r ? r->rows : 0);
    } else {
      const double n = static_cast<double>(rows);
      fmt::print("| {} | {:.0f} | {:.3f} | {:.3f} | {:.2f} | {:.2f} | {:.0f} | {:.1f} |\n", format,
                 mb, r->wall_s, r->cpu_s, n / r->wall_s / 1e6, n / r->cpu_s / 1e6, mb / r->wall_s,
                 static_cast<double>(r->rss_kb) / 1024.0);
    }
    std::fflush(stdout);
    fs::remove(path);
  }
  if (dir_arg.empty()) fs::remove_all(dir);
  return 0;
}
