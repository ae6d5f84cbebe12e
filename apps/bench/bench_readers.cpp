// peptflow_bench_readers - read throughput and peak memory of the camera readers added for
// the Cape Town and GATE users: ECAT HR++ list mode, GATE coincidences, track/ctrack `.a`,
// and the Birmingham modular camera; the ADAC Forte list mode and time-of-flight LoRs.
//
//   peptflow_bench_readers [--events N] [--dir DIR]
//                          [--formats ecat,gate,track,modular,adac,tof,tof_h5] [--chunk ROWS]
//
// Writes an N-event file of each format into DIR (default: a scratch folder under /tmp,
// removed afterwards) in chunks (ECAT with io::encode_ecat, GATE and track text with the
// C formats those programs use, modular with io::encode_modular, ADAC with io::encode_adac,
// time-of-flight LoRs as pept writes them: numpy's savetxt, "%.18e", under a
// "# t1 x1 y1 z1 x2 y2 z2 t2" header; tof_h5: the same LoRs through the HDF5 writer, with the
// column tof_dt), then reads each to the end in a
// fresh child process (so the child's peak RSS is the reader's alone) and prints a table: format,
// file size, rows, wall and CPU seconds, million events per CPU-second, peak RSS.
#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <thread>

#include "child_read.hpp"
#include "peptflow/core/parallel.hpp"
#include "peptflow/core/tof.hpp"
#include "peptflow/io/adac.hpp"
#include "peptflow/io/ecat.hpp"
#include "peptflow/io/modular.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"

namespace fs = std::filesystem;
using namespace peptflow;

namespace {

constexpr std::size_t kChunk = 100000;

/// N HR++ events at 100 per ms, uniform over views, bins and rings.
void write_ecat(const fs::path& path, std::size_t n) {
  const io::EcatOptions o;
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<int> view(0, 287), tang(-143, 143), ring(0, 47);
  std::FILE* f = std::fopen(path.string().c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  LorBatch b;
  for (std::size_t done = 0; done < n;) {
    b.clear();
    const std::size_t m = std::min(kChunk, n - done);
    for (std::size_t i = 0; i < m; ++i) {
      const int v = view(rng), t = tang(rng);
      const auto d1 = static_cast<std::uint32_t>((v + (t >> 1) + 576) % 576);
      const auto d2 = static_cast<std::uint32_t>((v - ((t + 1) >> 1) + 288 + 576) % 576);
      const auto p1 = io::ecat_endpoint(d1, static_cast<std::uint32_t>(ring(rng)), o);
      const auto p2 = io::ecat_endpoint(d2, static_cast<std::uint32_t>(ring(rng)), o);
      b.push_back({0.01 * static_cast<double>(done + i), p1[0], p1[1], p1[2], p2[0], p2[1], p2[2]});
    }
    const std::vector<std::uint8_t> bytes = io::encode_ecat(b, o);
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    done += m;
  }
  std::fclose(f);
}

/// N GATE coincidences, the 8-column mask, in GATE's number formats (%.23e times, %.3e mm).
void write_gate(const fs::path& path, std::size_t n) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> yz(-280.0, 280.0);
  std::FILE* f = std::fopen(path.string().c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 1e-5 * static_cast<double>(i);  // s: 100 per ms
    std::fprintf(f, " %.23e %.3e %.3e %.3e %.23e %.3e %.3e %.3e\n", t, -250.3, yz(rng), yz(rng),
                 t + 3e-9, 246.0, yz(rng), yz(rng));
  }
  std::fclose(f);
}

/// N track/ctrack locations in their C format, after a ctrack header.
void write_track(const fs::path& path, std::size_t n) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> xyz(-200.0, 200.0);
  std::FILE* f = std::fopen(path.string().c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  std::fprintf(f,
               "\nSeparation=\n\nf(opt) :  0.460\n\nFixed slices:    500 events/slice,    1 "
               "locations/slice\n\n");
  for (std::size_t i = 0; i < n; ++i)
    std::fprintf(f, "%10.1f%10.1f%10.1f%10.1f%10.1f%10.1f%10.2f%5d\n", 0.5 * static_cast<double>(i),
                 xyz(rng), xyz(rng), xyz(rng), 1.5, 0.0, 0.0, 230);
  std::fclose(f);
}

/// N modular-camera events (pept's set-up, board 0, module pairs whose buckets are both
/// placed), 2 ticks apart, in buffers of 4096 words.
void write_modular(const fs::path& path, std::size_t n) {
  static constexpr std::uint32_t kPairs[] = {4,  5,  6,  7,  10, 11, 12, 13,
                                             16, 17, 18, 19, 22, 23, 24, 25};
  std::mt19937_64 rng(4);
  std::uniform_int_distribution<std::uint32_t> pair(0, 15), q(0, 3), seg(0, 7);
  std::FILE* f = std::fopen(path.string().c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  std::vector<io::ModularEvent> events;
  for (std::size_t done = 0; done < n;) {
    events.clear();
    const std::size_t m = std::min(kChunk, n - done);
    for (std::size_t i = 0; i < m; ++i)
      events.push_back({2 * (done + i), kPairs[pair(rng)], 0, q(rng), q(rng), seg(rng), seg(rng),
                        q(rng), q(rng)});
    std::vector<std::uint8_t> bytes = io::encode_modular(events);
    // Every chunk is a complete file: keep the header only in the first.
    const std::size_t skip = done == 0 ? 0 : 1000;
    std::fwrite(bytes.data() + skip, 1, bytes.size() - skip, f);
    done += m;
  }
  std::fclose(f);
}

/// N ADAC Forte LoRs, 100 per ms, uniform over the heads (600 mm apart), encoded 10^5 at a
/// time (1000 ms each) and joined into one file: every chunk after the first drops its
/// 1008-byte header and starts with its own buffer at its CPU time, with the time tag that
/// continues the previous chunk's (10 ticks of 1 us after its last word).
void write_adac(const fs::path& path, std::size_t n) {
  constexpr std::size_t kLors = 100000;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> xy(1.0, 600.0);
  std::FILE* f = std::fopen(path.string().c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  io::AdacEncodeOptions o;
  o.separation_mm = 600;
  o.ticks_per_ms = 1000;
  LorBatch b;
  for (std::size_t done = 0, k = 0; done < n; ++k) {
    b.clear();
    const std::size_t m = std::min(kLors, n - done);
    for (std::size_t i = 0; i < m; ++i)
      b.push_back({0.01 * static_cast<double>(i), xy(rng), xy(rng), 0.0, xy(rng), xy(rng), 600.0});
    o.start_cpu_ms = static_cast<std::uint32_t>(1000 * k);
    o.first_tag = static_cast<std::uint32_t>((k * kLors * 10) % 256);
    const std::vector<std::uint8_t> bytes = io::encode_adac(b, o);
    const std::size_t skip = k == 0 ? 0 : 1008;
    std::fwrite(bytes.data() + skip, 1, bytes.size() - skip, f);
    done += m;
  }
  std::fclose(f);
}

/// One chunk of time-of-flight LoRs: 100 per ms, uniform on two faces 600 mm apart, the
/// annihilation uniform along the line (t2 - t1 within +-2 ns).
void fill_tof(LorBatch& b, std::size_t first, std::size_t m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> xy(0.0, 600.0), u(0.0, 1.0);
  b.clear();
  b.add_extra(std::string(kTofColumn));
  for (std::size_t i = 0; i < m; ++i) {
    const double t = 0.01 * static_cast<double>(first + i);
    b.push_back({t, xy(rng), xy(rng), 0.0, xy(rng), xy(rng), 600.0});
    b.extras()[0].values.back() = (600.0 * (1.0 - 2.0 * u(rng))) / kLightMmPerMs;
  }
}

/// N time-of-flight LoRs in pept's layout (LineData.to_csv: numpy savetxt, "%.18e").
void write_tof(const fs::path& path, std::size_t n) {
  std::mt19937_64 rng(6);
  std::FILE* f = std::fopen(path.string().c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path.string());
  std::fputs("# t1 x1 y1 z1 x2 y2 z2 t2\n", f);
  LorBatch b;
  std::string buf;
  for (std::size_t done = 0; done < n;) {
    const std::size_t m = std::min(kChunk, n - done);
    fill_tof(b, done, m, rng);
    buf.clear();
    for (std::size_t i = 0; i < m; ++i)
      fmt::format_to(std::back_inserter(buf),
                     "{:.18e} {:.18e} {:.18e} {:.18e} {:.18e} {:.18e} {:.18e} {:.18e}\n", b(i, 0),
                     b(i, 1), b(i, 2), b(i, 3), b(i, 4), b(i, 5), b(i, 6),
                     b(i, 0) + b.extras()[0].values[i]);
    std::fwrite(buf.data(), 1, buf.size(), f);
    done += m;
  }
  std::fclose(f);
}

/// The same LoRs through the HDF5 writer (t, x1..z2, tof_dt).
void write_tof_h5(const fs::path& path, std::size_t n) {
  std::mt19937_64 rng(6);
  auto w = io::create_lor_writer(path);
  LorBatch b;
  for (std::size_t done = 0; done < n;) {
    const std::size_t m = std::min(kChunk, n - done);
    fill_tof(b, done, m, rng);
    w->write(b);
    done += m;
  }
  w->commit();
}

/// How every child opens its file (the modular camera needs its tick and geometry).
io::ReadOptions read_options() {
  io::ReadOptions o;
  o.modular.tick_ms = 0.0005;
  o.modular.buckets = io::modular_pept_geometry();
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t events = 10'000'000, chunk = 1 << 16;
  std::string dir_arg, formats = "ecat,gate,track,modular,adac,tof,tof_h5";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_readers: %s needs a value\n", name);
        std::exit(2);
      }
      return std::string(argv[++i]);
    };
    if (a == "--read") {
      const std::string path = value("--read");
      return bench::read_child(path, std::stoul(value("chunk")), read_options());
    }
    if (a == "--events")
      events = std::stoul(value("--events"));
    else if (a == "--dir")
      dir_arg = value("--dir");
    else if (a == "--formats")
      formats = value("--formats");
    else if (a == "--chunk")
      chunk = std::stoul(value("--chunk"));
    else {
      std::fprintf(stderr,
                   "usage: peptflow_bench_readers [--events N] [--dir DIR] "
                   "[--formats ecat,gate,track,modular,adac,tof,tof_h5] [--chunk ROWS]\n");
      return 2;
    }
  }
  const fs::path dir = dir_arg.empty() ? fs::temp_directory_path() /
                                             fmt::format("peptflow-bench-readers-{}", getpid())
                                       : fs::path(dir_arg);
  fs::create_directories(dir);
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  fmt::print("peptflow_bench_readers: {} events per file, chunk {} rows, {} hardware threads\n\n",
             events, chunk, available_cores());
  fmt::print("| format | file MB | rows | wall s | CPU s | M events / CPU-s | peak RSS MB |\n");
  fmt::print("|---|---:|---:|---:|---:|---:|---:|\n");
  for (const std::string& format : bench::split_list(formats)) {
    fs::path path;
    if (format == "ecat") {
      write_ecat(path = dir / "bench_1.lm", events);
    } else if (format == "gate") {
      write_gate(path = dir / "bench_Coincidences.dat", events);
    } else if (format == "track") {
      write_track(path = dir / "bench.a", events);
    } else if (format == "modular") {
      write_modular(path = dir / "bench_modular.dat", events);
    } else if (format == "adac") {
      write_adac(path = dir / "bench.da01", events);
    } else if (format == "tof") {
      write_tof(path = dir / "bench_tof.txt", events);
    } else if (format == "tof_h5") {
      write_tof_h5(path = dir / "bench_tof.h5", events);
    } else {
      fmt::print(stderr, "unknown format {}\n", format);
      return 2;
    }
    const double mb = static_cast<double>(fs::file_size(path)) / 1e6;
    int status = 0;
    const auto r = bench::read_in_child(self, path, chunk, status);
    if (!r)
      fmt::print("| {} | {:.0f} | read failed (status {}) |\n", format, mb, status);
    else
      fmt::print("| {} | {:.0f} | {} | {:.2f} | {:.2f} | {:.2f} | {:.1f} |\n", format, mb, r->rows,
                 r->wall_s, r->cpu_s, static_cast<double>(r->rows) / r->cpu_s / 1e6,
                 static_cast<double>(r->rss_kb) / 1024.0);
    std::fflush(stdout);
    fs::remove(path);
  }
  if (dir_arg.empty()) fs::remove_all(dir);
  return 0;
}
