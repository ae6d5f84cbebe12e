// apps/bench/child_read.hpp - reading a file to its end in a child process, timed (wall,
// CPU, peak RSS of the child alone), for peptflow_bench_io and peptflow_bench_readers.
#pragma once

#include <fmt/format.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "list.hpp"
#include "peptflow/io/reader.hpp"

namespace peptflow::bench {

/// What one child read: rows, wall and CPU seconds, peak RSS (kB), a checksum of the times.
struct ChildRead {
  std::size_t rows = 0;
  double wall_s = 0, cpu_s = 0;
  long rss_kb = 0;
  double checksum = 0;
};

/// Child mode: reads `path` to the end (LoRs or locations, as probe() says) in chunks of
/// `chunk` rows and prints "rows wall_s cpu_s maxrss_kB checksum" on stdout.
inline int read_child(const std::string& path, std::size_t chunk,
                      const io::ReadOptions& options = {}) {
  const auto start = std::chrono::steady_clock::now();
  ChildRead r;
  auto drain = [&](auto reader, auto batch) {
    while (reader->next(batch, chunk)) {
      r.rows += batch.size();
      r.checksum += batch(batch.size() - 1, 0);
    }
  };
  if (io::probe(path, options).kind == io::DataKind::lors)
    drain(io::open_lors({path}, options), LorBatch{});
  else
    drain(io::open_locations({path}, options), LocationBatch{});
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  r.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
            static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
  std::printf("%zu %.6f %.6f %ld %g\n", r.rows, r.wall_s, r.cpu_s, ru.ru_maxrss, r.checksum);
  return 0;
}

/// Runs `self --read PATH CHUNK` (the program's child mode) and parses its line; nothing
/// if the child failed (`status` says how).
inline std::optional<ChildRead> read_in_child(const std::string& self,
                                              const std::filesystem::path& path, std::size_t chunk,
                                              int& status) {
  const std::string cmd = fmt::format("'{}' --read '{}' {}", self, path.string(), chunk);
  std::FILE* p = popen(cmd.c_str(), "r");
  ChildRead r;
  const bool ok = p && std::fscanf(p, "%zu %lf %lf %ld %lf", &r.rows, &r.wall_s, &r.cpu_s,
                                   &r.rss_kb, &r.checksum) == 5;
  status = p ? pclose(p) : -1;
  if (!ok || status != 0) return std::nullopt;
  return r;
}

}  // namespace peptflow::bench
