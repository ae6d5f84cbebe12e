// peptflow_bench_hdf5: write a 10^7-LoR HDF5 file of random data, then stream it back with
// reads of 2^14, 2^16 and 2^18 rows and print a table: rows per read, seconds, million
// LoRs/s and peak RSS.
//
// The write and each read run in a fresh process (this program re-executed with --write or
// --read) while the parent stays small, so that a read's peak RSS (getrusage ru_maxrss,
// which Linux carries over exec from the parent) is its own, not the writer's. The CPU
// column (user + system seconds of the reading process) is the honest figure on a shared
// machine, where wall time also counts the time other processes held the cores.
// The file was just written, so it is read from the page cache: this measures peptflow
// and HDF5, not the disk.
//
//   peptflow_bench_hdf5 [--rows N] [--file PATH] [--chunk-rows R] [--extras] [--deflate L]
//                       [--repeat K] [--keep]
#include <fmt/format.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/io/hdf5.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux: kilobytes
}

double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto s = [](const timeval& tv) {
    return static_cast<double>(tv.tv_sec) + 1e-6 * static_cast<double>(tv.tv_usec);
  };
  return s(usage.ru_utime) + s(usage.ru_stime);
}

/// Child mode: stream the whole file with reads of `max_rows`, print one table row.
int read_file(const fs::path& path, std::size_t max_rows) {
  const auto start = Clock::now();
  const double cpu_start = cpu_seconds();
  auto reader = peptflow::io::open_hdf5_lors(path);
  peptflow::LorBatch batch;
  std::uint64_t rows = 0;
  double checksum = 0;  // touch the data so that nothing can be skipped
  while (reader->next(batch, max_rows)) {
    rows += batch.size();
    checksum += batch(batch.size() - 1, peptflow::LorBatch::x1);
  }
  const double s = seconds_since(start);
  const double cpu = cpu_seconds() - cpu_start;
  if (rows != reader->info().declared_rows.value_or(0)) {
    fmt::print(stderr, "read {} rows, file declares {}\n", rows, *reader->info().declared_rows);
    return 1;
  }
  const double n = static_cast<double>(rows);
  fmt::print("{:>10}  {:>8.3f}  {:>8.1f}  {:>8.3f}  {:>8.1f}  {:>12.1f}   (checksum {:.4g})\n",
             max_rows, s, n / s / 1e6, cpu, n / cpu / 1e6, peak_rss_mb(), checksum);
  return 0;
}

/// Writes `rows` random LoRs (sorted times, coordinates in a 600 mm camera) in 2^16-row batches.
double write_file(const fs::path& path, std::uint64_t rows, std::size_t chunk_rows, bool extras,
                  int deflate) {
  const auto start = Clock::now();
  peptflow::io::WriteOptions options;
  options.provenance.command = "peptflow_bench_hdf5";
  options.separation_mm = 600.0;
  peptflow::io::Hdf5WriteOptions layout;
  layout.chunk_rows = chunk_rows;
  layout.deflate_level = deflate;
  auto writer = peptflow::io::create_hdf5_lor_writer(path, options, layout);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> xy(-300.0, 300.0), dt(0.0, 0.02);
  peptflow::LorBatch batch;
  if (extras) {
    batch.add_extra("energy_keV");
    batch.add_extra("detector");
  }
  double t = 0;
  constexpr std::size_t kBatch = std::size_t{1} << 16;
  for (std::uint64_t done = 0; done < rows;) {
    const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(kBatch, rows - done));
    batch.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      t += dt(rng);
      double* r = batch.row(i).data();
      r[0] = t;
      r[1] = xy(rng), r[2] = xy(rng), r[3] = 0.0;
      r[4] = xy(rng), r[5] = xy(rng), r[6] = 600.0;
      for (auto& e : batch.extras()) e.values[i] = xy(rng);
    }
    writer->write(batch);
    done += n;
  }
  writer->commit();
  return seconds_since(start);
}

/// Runs this program again with `args` and waits; false if it failed.
bool run_child(const std::vector<std::string>& args) {
  std::fflush(stdout);
  const std::string self = "/proc/self/exe";
  std::vector<char*> argv{const_cast<char*>(self.c_str())};
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
    throw peptflow::IoError("run", self, std::strerror(errno));
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

int run(int argc, char** argv) {
  std::uint64_t rows = 10'000'000;
  fs::path file = fs::temp_directory_path() / "peptflow_bench_hdf5.h5";
  std::size_t chunk_rows = 65536;
  bool extras = false, keep = false;
  int deflate = 0, repeat = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw peptflow::OptionError(a, "needs a value");
      return argv[++i];
    };
    if (a == "--read") {
      const fs::path path = value();
      return read_file(path, std::stoul(value()));
    } else if (a == "--write") {  // child: --write PATH ROWS CHUNK_ROWS EXTRAS DEFLATE
      const fs::path path = value();
      const std::uint64_t n = std::stoull(value());
      const std::size_t chunk = std::stoul(value());
      const bool with_extras = value() == "1";
      const int level = std::stoi(value());
      const double cpu0 = cpu_seconds();
      const double ws = write_file(path, n, chunk, with_extras, level);
      const double wcpu = cpu_seconds() - cpu0;
      fmt::print("file        {} ({:.0f} MB, {} LoRs, {} columns, dataset chunks of {} rows{})\n",
                 path.string(), static_cast<double>(fs::file_size(path)) / 1e6, n,
                 with_extras ? 9 : 7, chunk, level ? fmt::format(", deflate {}", level) : "");
      fmt::print(
          "write       {:.3f} s wall (incl. random numbers and fsync), {:.3f} s CPU, "
          "peak RSS {:.1f} MB\n",
          ws, wcpu, peak_rss_mb());
      return 0;
    } else if (a == "--rows") {
      rows = std::stoull(value());
    } else if (a == "--file") {
      file = value();
    } else if (a == "--chunk-rows") {
      chunk_rows = std::stoul(value());
    } else if (a == "--deflate") {
      deflate = std::stoi(value());
    } else if (a == "--repeat") {
      repeat = std::stoi(value());
    } else if (a == "--extras") {
      extras = true;
    } else if (a == "--keep") {
      keep = true;
    } else {
      throw peptflow::OptionError(a, "unknown option");
    }
  }

  if (!run_child({"--write", file.string(), std::to_string(rows), std::to_string(chunk_rows),
                  extras ? "1" : "0", std::to_string(deflate)}))
    return 1;
  fmt::print(
      "\nread rows: rows per next(); wall and CPU (user + system) seconds of the reading\n"
      "process and the rates they give; peak RSS of the reading process (ru_maxrss)\n\n");
  fmt::print("{:>10}  {:>8}  {:>8}  {:>8}  {:>8}  {:>12}\n", "read rows", "wall s", "MLoR/s",
             "CPU s", "MLoR/s", "peak RSS MB");
  for (std::size_t max_rows : {std::size_t{1} << 14, std::size_t{1} << 16, std::size_t{1} << 18})
    for (int k = 0; k < repeat; ++k)
      if (!run_child({"--read", file.string(), std::to_string(max_rows)})) return 1;
  if (!keep) fs::remove(file);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    fmt::print(stderr, "peptflow_bench_hdf5: {}\n", e.what());
    return 1;
  }
}
