// peptflow_bench_kernel: speed and error of the in-memory reconstruction kernels (birmingham,
// robust, multi) on one thread, against a baseline build of this same program (linked with
// an older libpeptflow.a: configure with -DPEPTFLOW_BENCH_BASELINE_LIB=/path/libpeptflow.a,
// which adds the target peptflow_bench_kernel_baseline).
//
// The standard scene (a tracer on a 60 mm circle at 1 rev/s, sigma 4 mm; corrupt fractions
// --corrupt, half scattered, half random; samples of 200, fopt 0.5) is simulated in each
// child process with the same seed, then reconstructed --repeat times on one thread; the best
// thread CPU time is the figure (M LoRs per CPU-second). The children of the two binaries are
// run alternately (--rounds times each, the best kept) so that they see the same machine
// load. Each child writes its locations (raw doubles); the parent prints, per method and
// corrupt fraction, both speeds, their ratio, the RMS error against the truth and the largest
// difference of a location between the binaries (mm) and of its error column.
//
//   peptflow_bench_kernel [--baseline OLD_BENCH_KERNEL] [--lors 2000000]
//       [--methods birmingham,robust,multi] [--corrupt 0.2,0.6] [--repeat 3] [--rounds 2]
//       [--sigma 4] [--n 200] [--baseline-args ARGS]
//   (--sigma: the endpoint blur sigma in mm, --n: LoRs per sample: other scenes than the
//   standard one, to check that a change is not tuned to it; ARGS are added to the
//   baseline's child command line, e.g. --baseline this-program --baseline-args
//   "--tukey-c-efficient 0" compares the robust method with its estimator before 2026-12)
//   (pin with taskset -c 0: children inherit the CPU mask)
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "list.hpp"
#include "peptflow/core/batch.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/reconstruct/reconstruct.hpp"
#include "peptflow/sim/evaluate.hpp"
#include "peptflow/sim/simulator.hpp"

namespace {

using namespace peptflow;

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

sim::Scene standard_scene() {
  sim::Scene scene;
  scene.tracers.push_back(sim::Tracer{sim::Circle{}, 1.0});
  return scene;
}

/// The scene's blur and sample size (the standard scene: 4 mm, 200 LoRs).
struct SceneKnobs {
  double sigma_mm = 4.0;
  std::size_t sample_size = 200;
  double tukey_c_efficient = -1;  ///< child: >= 0 overrides the option (0: tukey_c only)
};

LorBatch simulate(const sim::Scene& scene, double corrupt, std::size_t lors, double sigma_mm) {
  sim::SimulationOptions o;
  o.camera.blur_fwhm_mm = sigma_mm / sim::kSigmaPerFwhm;
  o.camera.rate_model = sim::RateModel::constant;
  o.camera.scatter_fraction = corrupt / 2;
  o.camera.random_fraction = corrupt / 2;
  o.seed = 2024;
  o.max_lors = lors;
  sim::Simulator s(scene, o);
  LorBatch all, chunk;
  all.reserve(lors);
  while (s.next(chunk, 1 << 16)) {
    chunk.extras().clear();
    all.append(chunk);
  }
  return all;
}

/// Child: prints "cpu_seconds rms_3d locations" and writes the locations to `out`.
int child(const std::string& method, double corrupt, std::size_t lors, int repeat,
          const std::string& out, const SceneKnobs& knobs) {
  const sim::Scene scene = standard_scene();
  const LorBatch data = simulate(scene, corrupt, lors, knobs.sigma_mm);
  reconstruct::ReconstructOptions o;
  o.method = reconstruct::reconstruct_method_from_string(method, "--method");
  o.sample_size = knobs.sample_size;
  o.threads = 1;
  if (knobs.tukey_c_efficient >= 0) o.birmingham.tukey_c_efficient = knobs.tukey_c_efficient;
  o.birmingham.fopt = 0.5;
  LocationBatch locs;
  double best = 1e300;
  for (int k = 0; k < repeat; ++k) {
    const double c0 = thread_cpu_seconds();
    locs = reconstruct::reconstruct(data, o);
    best = std::min(best, thread_cpu_seconds() - c0);
  }
  locs.extras().clear();
  const auto err = sim::errors_against_scene(locs, scene);
  std::ofstream f(out, std::ios::binary);
  const auto& v = locs.storage();
  f.write(reinterpret_cast<const char*>(v.data()),
          static_cast<std::streamsize>(v.size() * sizeof(double)));
  if (!f) throw IoError("write", out, "cannot write locations");
  fmt::print("{:.9f} {:.6f} {}\n", best, err.rms_3d, locs.size());
  return 0;
}

struct Result {
  double cpu = 1e300, rms = 0;
  std::size_t count = 0;
  std::vector<double> values;  // row-major locations: t x y z error n
};

Result run_child(const std::string& bin, const std::string& method, double corrupt,
                 std::size_t lors, int repeat, const std::string& out, const SceneKnobs& knobs,
                 const std::string& args = "") {
  // The scene knobs are passed only when they differ from the standard scene, so that
  // older builds of this program (which do not know them) serve as baselines there.
  std::string extra = args.empty() ? "" : " " + args;
  if (knobs.sigma_mm != SceneKnobs{}.sigma_mm) extra += fmt::format(" --sigma {}", knobs.sigma_mm);
  if (knobs.sample_size != SceneKnobs{}.sample_size)
    extra += fmt::format(" --n {}", knobs.sample_size);
  const std::string cmd =
      fmt::format("'{}' --child --method {} --corrupt {} --lors {} --repeat {}{} --out '{}'", bin,
                  method, corrupt, lors, repeat, extra, out);
  std::unique_ptr<FILE, int (*)(FILE*)> p(popen(cmd.c_str(), "r"), pclose);
  if (!p) throw Error("cannot run " + bin);
  Result r;
  if (std::fscanf(p.get(), "%lf %lf %zu", &r.cpu, &r.rms, &r.count) != 3)
    throw Error("no result from " + cmd);
  std::ifstream f(out, std::ios::binary | std::ios::ate);
  const auto bytes = static_cast<std::size_t>(f.tellg());
  r.values.resize(bytes / sizeof(double));
  f.seekg(0);
  f.read(reinterpret_cast<char*>(r.values.data()), static_cast<std::streamsize>(bytes));
  return r;
}

/// Largest |difference| of x, y, z (mm) and of the error column between two location sets
/// (infinity when their counts differ).
std::pair<double, double> max_deviation(const Result& a, const Result& b) {
  constexpr double inf = 1e300;
  if (a.values.size() != b.values.size()) return {inf, inf};
  double dx = 0, de = 0;
  for (std::size_t i = 0; i + 6 <= a.values.size(); i += 6) {
    for (std::size_t k = 1; k <= 3; ++k)
      dx = std::max(dx, std::abs(a.values[i + k] - b.values[i + k]));
    de = std::max(de, std::abs(a.values[i + 4] - b.values[i + 4]));
  }
  return {dx, de};
}

}  // namespace

int main(int argc, char** argv) try {
  std::string baseline, baseline_args, methods = "birmingham,robust,multi", corrupt = "0.2,0.6",
                                       method, out;
  std::string self = argv[0];
  std::size_t lors = 2000000;
  int repeat = 3, rounds = 2;
  bool is_child = false;
  double child_corrupt = 0.2;
  SceneKnobs knobs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw Error("option " + a + " needs a value");
      return argv[++i];
    };
    if (a == "--child")
      is_child = true;
    else if (a == "--baseline")
      baseline = next();
    else if (a == "--baseline-args")
      baseline_args = next();
    else if (a == "--methods")
      methods = next();
    else if (a == "--method")
      method = next();
    else if (a == "--corrupt")
      corrupt = next();
    else if (a == "--lors")
      lors = std::stoul(next());
    else if (a == "--repeat")
      repeat = std::stoi(next());
    else if (a == "--rounds")
      rounds = std::stoi(next());
    else if (a == "--out")
      out = next();
    else if (a == "--sigma")
      knobs.sigma_mm = std::stod(next());
    else if (a == "--n")
      knobs.sample_size = std::stoul(next());
    else if (a == "--tukey-c-efficient")
      knobs.tukey_c_efficient = std::stod(next());
    else
      throw Error("unknown option " + a);
  }
  if (is_child) {
    child_corrupt = std::stod(corrupt);
    return child(method, child_corrupt, lors, repeat, out, knobs);
  }
  fmt::print(
      "peptflow_bench_kernel: standard scene, {} LoRs, N {}, sigma {} mm, fopt 0.5, one "
      "thread, best of {} x {} runs\n\n",
      lors, knobs.sample_size, knobs.sigma_mm, repeat, rounds);
  fmt::print(
      "| method     | corr. | old M/s | new M/s | new/old | old rms | new rms | max dx mm | "
      "max d err |\n|------------|-------|---------|---------|---------|---------|---------|"
      "-----------|-----------|\n");
  const std::string tmp = "/tmp/peptflow-bench-kernel-" + std::to_string(::getpid());
  for (const auto& m : bench::split_list(methods)) {
    for (const auto& cs : bench::split_list(corrupt)) {
      const double c = std::stod(cs);
      Result nw, old;
      for (int r = 0; r < rounds; ++r) {
        Result x = run_child(self, m, c, lors, repeat, tmp + ".new", knobs);
        if (x.cpu < nw.cpu) nw = std::move(x);
        if (baseline.empty()) continue;
        Result y = run_child(baseline, m, c, lors, repeat, tmp + ".old", knobs, baseline_args);
        if (y.cpu < old.cpu) old = std::move(y);
      }
      const double l = static_cast<double>(lors) / 1e6;
      if (baseline.empty()) {
        fmt::print(
            "| {:<10} | {:>4.0f}% |       - | {:>7.2f} |       - |       - | {:>7.3f} |         "
            "- |         - |\n",
            m, 100 * c, l / nw.cpu, nw.rms);
        continue;
      }
      const auto [dx, de] = max_deviation(old, nw);
      fmt::print(
          "| {:<10} | {:>4.0f}% | {:>7.2f} | {:>7.2f} | {:>6.2f}x | {:>7.3f} | {:>7.3f} | "
          "{:>9.2e} | {:>9.2e} |\n",
          m, 100 * c, l / old.cpu, l / nw.cpu, old.cpu / nw.cpu, old.rms, nw.rms, dx, de);
    }
  }
  std::remove((tmp + ".new").c_str());
  std::remove((tmp + ".old").c_str());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "peptflow_bench_kernel: %s\n", e.what());
  return 1;
}
