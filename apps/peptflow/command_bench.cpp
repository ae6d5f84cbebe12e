// peptflow bench : speed against error of every reconstruction method on the standard
// simulated scene (the standard scene of docs/reconstruction.md): faces 600 x 500 mm, 600 mm apart;
// a tracer on a 60 mm circle at 1 rev/s in the mid-plane; 20,000 LoRs/s; 20 % corrupt LoRs (half
// scattered, half random); Gaussian blur sigma = 4 mm. Prints a table and writes it as CSV and as
// an SVG plot (throughput against RMS error).
#include <fcntl.h>
#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <sstream>
#include <thread>
#include <type_traits>

#include "cli_options.hpp"
#include "commands.hpp"
#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/parallel.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
#include "peptflow/reconstruct/reconstruct.hpp"
#include "peptflow/report/svg.hpp"
#include "peptflow/sim/evaluate.hpp"
#include "peptflow/sim/simulator.hpp"

extern char** environ;

namespace peptflow::cli {

namespace {

namespace fs = std::filesystem;

template <class T>
std::vector<T> parse_list(const std::string& text, const char* option) {
  std::vector<T> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::istringstream is(item);
    T v{};
    // A '-' is no count: istream would wrap "-1" to 2^64 - 1 for an unsigned type.
    if ((std::is_unsigned_v<T> && item.find('-') != std::string::npos) || !(is >> v) || !is.eof())
      throw UsageError{fmt::format("bench: option '{}': '{}' is not a number", option, item)};
    out.push_back(v);
  }
  if (out.empty())
    throw UsageError{fmt::format("bench: option '{}' needs at least one value", option)};
  return out;
}

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Row {
  std::string method;
  double corrupt = 0;
  std::size_t sample_size = 0;
  double fopt = 0;
  double cpu_1t = 0, wall_1t = 0, wall_all = 0;  // LoRs/s
  double locations_per_s = 0;                    // per CPU-second of one thread
  double process = 0;  // LoRs/s of a whole `peptflow reconstruct` process (wall), 0: not run
  sim::TruthErrors err;
  std::size_t rejected = 0;
  bool timed = true;
};

/// A method under test: reconstructs `lors` with `threads` threads.
struct Method {
  std::string name;
  double fopt;
  std::function<LocationBatch(const LorBatch&, std::size_t sample_size, std::size_t threads)> run;
};

/// The standard camera, or the HR++ ring with the same blur, rate and fractions.
sim::CameraOptions bench_camera(sim::CameraGeometry geometry) {
  sim::CameraOptions c;
  c.geometry = geometry;
  return c;
}

/// A tracer on a 60 mm circle at 1 rev/s about the centre of the field of view, in the plane
/// normal to z: for the faces (300, 250, 300), for the ring the origin.
sim::Scene standard_scene(const sim::CameraOptions& camera) {
  sim::Circle circle;
  circle.centre = camera.centre();
  sim::Scene scene;
  scene.tracers.push_back(sim::Tracer{circle, 1.0});
  return scene;
}

LorBatch simulate(const sim::Scene& scene, const sim::CameraOptions& camera, double corrupt,
                  std::size_t lors, std::uint64_t seed) {
  sim::SimulationOptions o;
  o.camera = camera;
  o.camera.rate_model = sim::RateModel::constant;  // exactly 20,000 LoRs/s and the fractions asked
  o.camera.scatter_fraction = corrupt / 2;
  o.camera.random_fraction = corrupt / 2;
  o.seed = seed;
  o.max_lors = lors;
  sim::Simulator s(scene, o);
  LorBatch all, chunk;
  all.reserve(lors);
  while (s.next(chunk, 1 << 16)) all.append(chunk);
  return all;
}

/// Least squares over only the true LoRs of each sample: the floor for one sample.
LocationBatch oracle(const LorBatch& lors, std::size_t n) {
  const ExtraColumn* origin = lors.find_extra(sim::kOriginColumn);
  reconstruct::BirminghamOptions o;
  o.fopt = 1.0;
  reconstruct::SampleWorkspace ws;
  std::vector<double> rows;
  LocationBatch out;
  for (std::size_t s = 0; s + n <= lors.size(); s += n) {
    rows.clear();
    for (std::size_t i = s; i < s + n; ++i)
      if (origin && origin->values[i] > 0)
        rows.insert(rows.end(), lors.row(i).begin(), lors.row(i).end());
    const auto r = reconstruct::locate_sample(rows.data(), rows.size() / 7, o, ws);
    if (r.valid) out.push_back({r.t, r.x, r.y, r.z, r.error, static_cast<double>(r.n_used)});
  }
  return out;
}

/// A temporary directory for the whole-process runs, removed with everything in it.
struct TempDir {
  fs::path path;
  TempDir() : path(fs::temp_directory_path() / fmt::format("peptflow-bench-{}", ::getpid())) {
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

/// The scene's LoRs as an HDF5 file (no extra columns), the input of the whole-process runs.
fs::path write_input(const LorBatch& data, const fs::path& dir, std::size_t index) {
  LorBatch plain = data;
  plain.extras().clear();
  const fs::path path = dir / fmt::format("scene-{}.h5", index);
  auto w = io::create_lor_writer(path);
  w->write(plain);
  w->commit();
  return path;
}

/// Wall seconds of one `peptflow reconstruct INPUT -o OUTPUT` on one thread, run as a user
/// runs it: this executable (/proc/self/exe) in a child process, output to /dev/null.
double whole_process_seconds(const fs::path& input, const fs::path& output,
                             const std::string& method, std::size_t n, double fopt) {
  std::vector<std::string> argv{"/proc/self/exe",
                                "reconstruct",
                                input.string(),
                                "-o",
                                output.string(),
                                "--method",
                                method,
                                "--sample-size",
                                std::to_string(n),
                                "--threads",
                                "1"};
  if (fopt > 0.0) {
    argv.emplace_back("--fopt");
    argv.push_back(fmt::format("{}", fopt));
  }
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw Error("bench: cannot start the whole-process run (/proc/self/exe)");
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw Error("bench: waitpid failed for the whole-process run");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error(
        fmt::format("bench: the whole-process run `peptflow reconstruct {} --method {}` "
                    "failed",
                    input.string(), method));
  return s;
}

/// The best of `repeat` whole-process runs of method `m` on `input`.
double best_process_seconds(const fs::path& input, const fs::path& output, const Method& m,
                            std::size_t n, int repeat) {
  double best = 1e300;
  for (int k = 0; k < repeat; ++k)
    best = std::min(best, whole_process_seconds(input, output, m.name, n, m.fopt));
  return best;
}

void print_row(const Row& r, std::size_t cores) {
  auto m = [](double v) { return v > 0 ? fmt::format("{:.2f}", v / 1e6) : std::string("-"); };
  fmt::print(
      "| {:<10} | {:>4.0f}% | {:>5} | {:>4} | {:>7} | {:>7} | {:>7} | {:>7} | {:>9} | {:>6.3f} | "
      "{:>6.3f} | {:>6.3f} | {:>6.3f} | {:>4} |\n",
      r.method, 100 * r.corrupt, r.sample_size, r.fopt > 0 ? fmt::format("{:.2f}", r.fopt) : "-",
      m(r.cpu_1t), m(r.wall_1t), m(r.wall_all), m(r.process),
      r.timed ? fmt::format("{:.0f}", r.locations_per_s) : "-", r.err.rms_x, r.err.rms_y,
      r.err.rms_z, r.err.rms_3d, r.rejected);
  (void)cores;
  std::fflush(stdout);
}

std::string to_csv(const std::vector<Row>& rows, std::size_t cores) {
  std::string csv = fmt::format(
      "method,corrupt_fraction,sample_size,fopt,lors_per_s_1thread_cpu,lors_per_s_1thread_wall,"
      "lors_per_s_{}threads_wall,lors_per_s_whole_process_1thread_wall,locations_per_s_1thread_cpu,"
      "rms_x_mm,rms_y_mm,rms_z_mm,rms_3d_mm,rejected\n",
      cores);
  for (const auto& r : rows)
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", r.method, r.corrupt,
                       r.sample_size, r.fopt, r.cpu_1t, r.wall_1t, r.wall_all, r.process,
                       r.locations_per_s, r.err.rms_x, r.err.rms_y, r.err.rms_z, r.err.rms_3d,
                       r.rejected);
  return csv;
}

/// Speed (one thread) against 3-D RMS error on the standard scene, one series per method
/// and fopt, points along the sample size; the oracle as a dashed line.
std::string to_svg(const std::vector<Row>& rows, double standard_corrupt, const char* scene_name) {
  std::vector<report::Series> series;
  std::vector<std::string> keys;
  for (const auto& r : rows) {
    if (r.corrupt != standard_corrupt || !r.timed) continue;
    const std::string key =
        r.method == "multi" ? r.method : fmt::format("{} fopt {}", r.method, r.fopt);
    auto it = std::find(keys.begin(), keys.end(), key);
    if (it == keys.end()) {
      keys.push_back(key);
      series.push_back(report::Series{.label = key});
      it = keys.end() - 1;
    }
    auto& s = series[static_cast<std::size_t>(it - keys.begin())];
    s.x.push_back(r.cpu_1t / 1e6);
    s.y.push_back(r.err.rms_3d);
    s.point_labels.push_back(fmt::format("N={}", r.sample_size));
  }
  // The oracle (true LoRs only) at each sample size, as dashed horizontal lines across the plot.
  double x_lo = 1e300, x_hi = 0;
  for (const auto& s : series)
    for (double x : s.x) x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x);
  for (const auto& r : rows)
    if (r.corrupt == standard_corrupt && r.method == "oracle" && x_hi > 0)
      series.push_back(report::Series{.label = fmt::format("oracle N={}", r.sample_size),
                                      .x = {x_lo, x_hi},
                                      .y = {r.err.rms_3d, r.err.rms_3d},
                                      .style = report::Series::Style::line,
                                      .colour = "#999999",
                                      .dashed = true});
  report::PlotOptions o;
  o.title = fmt::format("Speed against error, {} ({:.0f}% corrupt LoRs)", scene_name,
                        100 * standard_corrupt);
  o.x_label = "million LoRs/s, one thread (CPU time)";
  o.y_label = "3-D RMS error against truth (mm)";
  o.log_x = true;
  o.y_min = 0;
  o.width = 760;
  o.height = 480;
  return report::xy_plot_svg(series, o);
}

}  // namespace

BenchResult run_benchmark(const BenchSettings& b, bool print) {
  const auto n_list = parse_list<std::size_t>(b.sample_sizes, "--sample-sizes");
  const auto fopt_list = parse_list<double>(b.fopts, "--fopts");
  const auto corrupt_list = parse_list<double>(b.corrupt, "--corrupt");
  if (b.repeat < 1) throw UsageError{"bench: option '--repeat' must be at least 1"};
  for (const std::size_t n : n_list)  // 0 or 1 LoRs per sample never completes a sample
    if (n < 2 || n > 100000)
      throw UsageError{fmt::format("bench: option '--sample-sizes': {} is not in 2..100000", n)};
  if (b.threads > 4096) throw UsageError{"bench: option '--threads' must be at most 4096"};
  if (b.lors < 1000 || b.lors > 1'000'000'000)
    throw UsageError{fmt::format("bench: option '--lors': {} is not in 1000..1e9", b.lors)};
  const std::size_t cores = resolve_threads(b.threads);

  std::vector<Method> list;
  std::stringstream ms(b.methods);
  for (std::string name; std::getline(ms, name, ',');) {
    const auto m = reconstruct::reconstruct_method_from_string(name, "--methods");
    const bool multi = m == reconstruct::ReconstructMethod::multi;  // clustering: no fopt
    for (double fopt : multi ? std::vector<double>{0.0} : fopt_list)
      list.push_back({name, fopt, [m, fopt](const LorBatch& l, std::size_t n, std::size_t t) {
                        reconstruct::ReconstructOptions o;
                        o.method = m;
                        o.sample_size = n;
                        o.threads = t;
                        if (fopt > 0.0) o.birmingham.fopt = fopt;
                        LocationBatch out = reconstruct::reconstruct(l, o);
                        out.extras().clear();  // multi's per-sample cluster rank is not compared
                        return out;
                      }});
  }

  const sim::CameraOptions camera =
      bench_camera(sim::camera_geometry_from_string(b.camera.c_str(), "--camera"));
  const sim::Scene scene = standard_scene(camera);
  if (print) {
    fmt::print(
        "peptflow bench: {}, {} LoRs per scene, best of {} runs, {} threads for the "
        "multi-thread column\n",
        camera.geometry == sim::CameraGeometry::ring
            ? "ring camera (ECAT HR++: radius 419 mm, length 232.8 mm), circle about its centre"
            : "standard scene",
        b.lors, b.repeat, cores);
    fmt::print(
        "LoRs/s in millions (one thread per CPU-second, one thread and {} threads wall clock, "
        "and a whole `peptflow reconstruct` process of an HDF5 file on one thread, wall clock); "
        "locations/s per CPU-second; RMS in mm against truth\n\n",
        cores);
    fmt::print(
        "| method     | corr. |     N | fopt | 1t cpu  | 1t wall | {}t wall | process | locs/s    "
        "| "
        "rms x  | rms y  | rms z  | rms 3D | rej. |\n",
        cores);
    fmt::print(
        "|------------|-------|-------|------|---------|---------|---------|---------|-----------|-"
        "-"
        "------|--------|--------|--------|------|\n");
  }

  std::vector<Row> rows;
  std::optional<TempDir> tmp;
  if (b.whole_process) tmp.emplace();
  for (std::size_t ci = 0; ci < corrupt_list.size(); ++ci) {
    const double c = corrupt_list[ci];
    const LorBatch data = simulate(scene, camera, c, b.lors, b.seed + ci);
    const fs::path input = tmp ? write_input(data, tmp->path, ci) : fs::path();
    for (std::size_t n : n_list) {
      if (ci > 0 && n != 200) continue;
      Row o{.method = "oracle", .corrupt = c, .sample_size = n, .fopt = 1.0, .timed = false};
      o.err = sim::errors_against_scene(oracle(data, n), scene);
      if (print) print_row(o, cores);
      rows.push_back(o);
      for (const auto& m : list) {
        if (ci > 0 && m.fopt != 0.5 && m.fopt != 0.0) continue;
        Row r{.method = m.name, .corrupt = c, .sample_size = n, .fopt = m.fopt};
        LocationBatch one, all;
        double best_wall = 1e300, best_cpu = 1e300, best_all = 1e300;
        for (int k = 0; k < b.repeat; ++k) {
          const double c0 = thread_cpu_seconds();
          const auto t0 = std::chrono::steady_clock::now();
          one = m.run(data, n, 1);
          best_wall = std::min(
              best_wall,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
          best_cpu = std::min(best_cpu, thread_cpu_seconds() - c0);
          const auto t1 = std::chrono::steady_clock::now();
          all = m.run(data, n, cores);
          best_all = std::min(
              best_all,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
        }
        if (!(all == one))
          throw Error(
              fmt::format("bench: {} gave different results with 1 and {} threads", m.name, cores));
        const double l = static_cast<double>(data.size());
        r.cpu_1t = l / best_cpu, r.wall_1t = l / best_wall, r.wall_all = l / best_all;
        r.locations_per_s = static_cast<double>(one.size()) / best_cpu;
        if (tmp) r.process = l / best_process_seconds(input, tmp->path / "out.h5", m, n, b.repeat);
        r.err = sim::errors_against_scene(one, scene);
        r.rejected = data.size() / n > one.size() ? data.size() / n - one.size() : 0;
        if (print) print_row(r, cores);
        rows.push_back(r);
      }
    }
  }
  return BenchResult{
      to_csv(rows, cores),
      to_svg(rows, corrupt_list.front(),
             camera.geometry == sim::CameraGeometry::ring ? "HR++ ring" : "standard scene")};
}

int run_bench(const std::vector<std::string>& args) {
  po::options_description visible("options");
  BenchSettings b;
  b.whole_process = true;
  bool no_process = false;
  std::string csv, svg;
  visible.add_options()("lors", po::value(&b.lors)->default_value(b.lors),
                        "LoRs simulated per scene")(
      "sample-sizes", po::value(&b.sample_sizes)->default_value(b.sample_sizes),
      "LoRs per sample, comma separated")("fopts", po::value(&b.fopts)->default_value(b.fopts),
                                          "fractions of lines kept (Birmingham method)")(
      "corrupt", po::value(&b.corrupt)->default_value(b.corrupt),
      "corrupt fractions; the first is the standard scene (all sizes and fopts), the others run N "
      "= 200, fopt 0.5")("methods", po::value(&b.methods)->default_value(b.methods),
                         "methods: birmingham, robust, multi")(
      "threads", po::value(&b.threads)->default_value(b.threads),
      "threads of the multi-thread runs (0 = all cores)")(
      "repeat", po::value(&b.repeat)->default_value(b.repeat),
      "timing runs per row (the best is kept)")("seed", po::value(&b.seed)->default_value(b.seed),
                                                "simulation seed")("csv", po::value(&csv),
                                                                   "also write the table as CSV")(
      "svg", po::value(&svg), "also write speed against error as an SVG plot")(
      "camera", po::value(&b.camera)->default_value(b.camera),
      "faces (the standard scene) or ring (the ECAT HR++ ring of PEPT Cape Town)")(
      "no-process", po::bool_switch(&no_process),
      "leave out the whole-process column (a `peptflow reconstruct` child per row)");
  parse_command_line(
      "bench", "[options]",
      "Simulates the standard scene and times every reconstruction method against its\n"
      "RMS error (per axis and 3-D) with one thread and all threads; an oracle row (a fit\n"
      "of only the true LoRs of each sample) gives the floor for one sample.",
      visible, {}, {}, args);
  if (no_process) b.whole_process = false;
  for (const std::string& out : {csv, svg})  // refuse a bad output before the long run
    if (!out.empty()) check_output_path(out);
  const BenchResult r = run_benchmark(b, true);
  if (!csv.empty()) write_file_atomic(csv, r.csv);
  if (!svg.empty()) write_file_atomic(svg, r.svg);
  return 0;
}

}  // namespace peptflow::cli
