// peptflow_bench_multi - speed and accuracy of the multi-tracer reconstruction.
//
//   peptflow_bench_multi [--seconds S] [--seed N]
//
// Simulates the standard scene of docs/reconstruction.md (two parallel faces
// 600 x 500 mm, 600 mm apart; a tracer on a 60 mm radius circle about the z axis through
// (300, 250, 300) at 1 rev/s; 20,000 LoRs/s (Poisson); 20 % corrupt LoRs, half scattered,
// half random; endpoint blur sigma = 4 mm on x and y, truncated to the faces), the same
// with 60 % corrupt LoRs, and two two-tracer scenes (two tracers on that circle, 120 mm
// or 50 mm from each other; each gives half the LoRs). For each reconstruction it prints: cutpoints
// per sample, thousands of LoRs per CPU-second on one thread ("1T cpu": the speed of one core even
// on a shared machine) and per wall-clock second on one and two threads (reconstruction only, LoRs
// in memory; compare the wall columns with each other), RMS error per axis and 3-D against the
// truth (each location matched to the nearest true tracer at its time), the share of samples in
// which the right number of tracers was found, and the number of locations further than 10 mm from
// any tracer. "birmingham*" rows are a plain re-implementation of the Birmingham method (fopt 0.5,
// drop factor 1.5) inside this program, for comparison only.
//
// Scattering model (simple, for a benchmark): one of the two photons is deflected at a
// point uniform along its path, by an angle with cosine uniform in [0, 1], and must still
// reach its own face.
#include <fmt/format.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "peptflow/reconstruct/multi.hpp"

using namespace peptflow;
using namespace peptflow::reconstruct;
using Eigen::Vector3d;

namespace {

constexpr double kSep = 600.0, kFaceX = 600.0, kFaceY = 500.0, kSigma = 4.0;

/// A tracer on the circle: centre (300, 250, 300), radius 60 mm, 1 rev/s, phase `phase`.
Vector3d truth(double t_ms, double phase) {
  const double a = 2 * std::numbers::pi * t_ms / 1000.0 + phase;
  return {300 + 60 * std::cos(a), 250 + 60 * std::sin(a), 300};
}

struct Scene {
  std::string name;
  std::vector<double> phases;  // one tracer per phase
  double scatter = 0.1, random = 0.1;
};

bool on_face(double x, double y) { return x >= 0 && x <= kFaceX && y >= 0 && y <= kFaceY; }

LorBatch simulate(const Scene& sc, double seconds, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> blur(0.0, kSigma);
  std::exponential_distribution<double> gap(20.0);  // 20 LoRs per ms
  LorBatch b;
  b.reserve(static_cast<std::size_t>(seconds * 20000 * 1.01));
  auto blurred = [&](Vector3d& p) {
    for (;;) {
      const double x = p.x() + blur(rng), y = p.y() + blur(rng);
      if (on_face(x, y)) {
        p.x() = x, p.y() = y;
        return;
      }
    }
  };
  auto iso = [&]() {
    const double cz = 2 * uni(rng) - 1, ph = 2 * std::numbers::pi * uni(rng);
    const double sz = std::sqrt(1 - cz * cz);
    return Vector3d(sz * std::cos(ph), sz * std::sin(ph), cz);
  };
  // Where the ray p + s u (s > 0) meets its face (z = 0 if u.z < 0, else z = kSep).
  auto hit = [](const Vector3d& p, const Vector3d& u, Vector3d& out) {
    if (std::abs(u.z()) < 1e-9) return false;
    const double zf = u.z() > 0 ? kSep : 0.0;
    out = p + u * ((zf - p.z()) / u.z());
    return on_face(out.x(), out.y());
  };
  double t = 0;
  const double end = seconds * 1000.0;
  for (;;) {
    t += gap(rng);
    if (t >= end) break;
    const double r = uni(rng);
    Vector3d e1, e2;
    if (r < sc.random) {
      e1 = {kFaceX * uni(rng), kFaceY * uni(rng), 0};
      e2 = {kFaceX * uni(rng), kFaceY * uni(rng), kSep};
    } else {
      const bool scattered = r < sc.random + sc.scatter;
      const std::size_t k =
          std::min(sc.phases.size() - 1,
                   static_cast<std::size_t>(uni(rng) * static_cast<double>(sc.phases.size())));
      const Vector3d p = truth(t, sc.phases[k]);
      for (;;) {
        const Vector3d u = iso();
        if (!hit(p, u, e1) || !hit(p, -u, e2)) continue;
        if (scattered) {
          Vector3d& e = uni(rng) < 0.5 ? e1 : e2;
          const Vector3d dir = (e - p).normalized();
          const Vector3d s = p + (e - p) * uni(rng);
          // New direction: angle with cosine uniform in [0, 1] about `dir`.
          const double c = uni(rng), sn = std::sqrt(1 - c * c),
                       ph = 2 * std::numbers::pi * uni(rng);
          const Vector3d a = std::abs(dir.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
          const Vector3d e_1 = dir.cross(a).normalized(), e_2 = dir.cross(e_1);
          const Vector3d nd = c * dir + sn * (std::cos(ph) * e_1 + std::sin(ph) * e_2);
          Vector3d out;
          if (!hit(s, nd, out) || std::abs(out.z() - e.z()) > 1e-6) continue;
          e = out;
        }
        break;
      }
    }
    blurred(e1);
    blurred(e2);
    if (e1.z() > e2.z()) std::swap(e1, e2);
    b.push_back({t, e1.x(), e1.y(), e1.z(), e2.x(), e2.y(), e2.z()});
  }
  return b;
}

/// A plain Birmingham method (Parker et al. 1993) for comparison: fit, drop lines beyond
/// 1.5 x RMS distance, until floor(fopt N) remain (the closest ones in the last step).
LocationBatch birmingham(const LorBatch& lors, std::size_t n, double fopt) {
  LocationBatch out;
  std::vector<std::size_t> used, idx;
  std::vector<double> d2(n);
  for (std::size_t s = 0; s + n <= lors.size(); s += n) {
    used.resize(n);
    for (std::size_t i = 0; i < n; ++i) used[i] = s + i;
    const std::size_t target = static_cast<std::size_t>(std::floor(fopt * static_cast<double>(n)));
    Vector3d c;
    double rms = 0;
    for (;;) {
      Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
      Vector3d bb = Vector3d::Zero();
      for (std::size_t i : used) {
        const Vector3d p(lors(i, 1), lors(i, 2), lors(i, 3));
        const Vector3d u = (Vector3d(lors(i, 4), lors(i, 5), lors(i, 6)) - p).normalized();
        const Eigen::Matrix3d m = Eigen::Matrix3d::Identity() - u * u.transpose();
        a += m;
        bb += m * p;
      }
      c = a.ldlt().solve(bb);
      double sum = 0;
      for (std::size_t k = 0; k < used.size(); ++k) {
        const std::size_t i = used[k];
        const Vector3d p(lors(i, 1), lors(i, 2), lors(i, 3));
        const Vector3d u = (Vector3d(lors(i, 4), lors(i, 5), lors(i, 6)) - p).normalized();
        const Vector3d w = c - p;
        d2[k] = w.squaredNorm() - std::pow(w.dot(u), 2);
        sum += d2[k];
      }
      rms = std::sqrt(sum / static_cast<double>(used.size()));
      if (used.size() <= target) break;
      idx.resize(used.size());
      for (std::size_t k = 0; k < idx.size(); ++k) idx[k] = k;
      std::sort(idx.begin(), idx.end(),
                [&](std::size_t x, std::size_t y) { return d2[x] < d2[y]; });
      std::size_t keep = 0;
      while (keep < idx.size() && d2[idx[keep]] <= 2.25 * rms * rms) ++keep;
      keep = std::max(keep, target);
      if (keep == used.size()) keep = target;  // nothing beyond 1.5 rms: go to the target
      std::vector<std::size_t> next(keep);
      for (std::size_t k = 0; k < keep; ++k) next[k] = used[idx[k]];
      used.swap(next);
    }
    double tm = 0;
    for (std::size_t i : used) tm += lors(i, 0);
    out.push_back({tm / static_cast<double>(used.size()), c.x(), c.y(), c.z(), rms,
                   static_cast<double>(used.size())});
  }
  return out;
}

struct Accuracy {
  Vector3d rms = Vector3d::Zero();
  double rms3 = 0;
  std::size_t outliers = 0;
};

Accuracy accuracy(const LocationBatch& loc, const Scene& sc) {
  Accuracy a;
  for (std::size_t i = 0; i < loc.size(); ++i) {
    const Vector3d p(loc(i, 1), loc(i, 2), loc(i, 3));
    Vector3d best = Vector3d::Zero();
    double bn = 1e300;
    for (double ph : sc.phases) {
      const Vector3d d = p - truth(loc(i, 0), ph);
      if (d.norm() < bn) bn = d.norm(), best = d;
    }
    if (bn > 10) ++a.outliers;
    a.rms += best.cwiseProduct(best);
  }
  if (!loc.empty()) a.rms = (a.rms / static_cast<double>(loc.size())).cwiseSqrt();
  a.rms3 = a.rms.norm();
  return a;
}

/// Wall-clock seconds of f().
template <class F>
double seconds_of(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// CPU seconds the process spent in f() (all threads): for one thread, the time on one
/// core even when other processes share the machine.
template <class F>
double cpu_seconds_of(F&& f) {
  timespec a{}, b{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &a);
  f();
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &b);
  return static_cast<double>(b.tv_sec - a.tv_sec) +
         1e-9 * static_cast<double>(b.tv_nsec - a.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 30;
  std::uint64_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc)
      seconds = std::atof(argv[++i]);
    else if (a == "--seed" && i + 1 < argc)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else {
      std::fprintf(stderr, "usage: peptflow_bench_multi [--seconds S] [--seed N]\n");
      return 2;
    }
  }
  const std::vector<Scene> scenes = {
      {"standard (1 tracer, 20 % corrupt)", {0.0}, 0.1, 0.1},
      {"1 tracer, 60 % corrupt", {0.0}, 0.3, 0.3},
      {"2 tracers 120 mm apart, 20 % corrupt", {0.0, std::numbers::pi}, 0.1, 0.1},
      // Chord 2 r sin(d / 2) = 50 mm on the 60 mm radius circle.
      {"2 tracers 50 mm apart, 20 % corrupt", {0.0, 2 * std::asin(50.0 / 120.0)}, 0.1, 0.1},
  };
  struct Run {
    std::size_t scene;
    std::string method;  // "multi", "multi-cut", "birmingham*"
    std::size_t n;
    double maxd;
    std::size_t tracers;
    std::size_t partners = 20;  // MultiOptions::max_partners (0 = all pairs)
  };
  const std::vector<Run> runs = {
      {0, "birmingham*", 200, 0, 1}, {0, "multi", 200, 8, 1},      {0, "multi", 200, 8, 1, 0},
      {0, "multi", 200, 8, 1, 30},   {0, "multi", 200, 4, 1},      {0, "multi", 200, 12, 1},
      {0, "multi-cut", 200, 8, 1},   {0, "multi", 100, 8, 1},      {0, "multi", 300, 8, 1, 0},
      {0, "multi", 300, 8, 1},       {0, "multi", 200, 8, 0},      {1, "birmingham*", 200, 0, 1},
      {1, "multi", 200, 8, 1},       {1, "multi", 400, 8, 1},      {2, "multi", 200, 8, 2},
      {2, "multi", 400, 8, 2, 0},    {2, "multi", 400, 8, 2, 100}, {2, "multi", 400, 8, 2},
      {2, "multi", 400, 8, 0},       {2, "multi-cut", 400, 8, 2},  {3, "multi", 200, 8, 2},
      {3, "multi", 400, 8, 2, 0},    {3, "multi", 400, 8, 2},      {3, "multi", 400, 8, 0},
  };
  std::printf(
      "peptflow_bench_multi: %.0f s of simulated recording per scene (%.0f LoRs), seed %llu\n\n",
      seconds, seconds * 20000, static_cast<unsigned long long>(seed));
  std::printf("%-38s %-11s %5s %4s %5s %3s %7s %9s %9s %9s %6s %6s %6s %6s %7s %6s\n", "scene",
              "method", "N", "K", "maxd", "trc", "cut/smp", "1T cpu", "1T wall", "2T wall", "rms x",
              "rms y", "rms z", "3-D", "right %", ">10mm");
  std::vector<LorBatch> data;
  for (std::size_t s = 0; s < scenes.size(); ++s)
    data.push_back(simulate(scenes[s], seconds, seed + s));
  for (const Run& r : runs) {
    const Scene& sc = scenes[r.scene];
    const LorBatch& lors = data[r.scene];
    LocationBatch loc;
    double t1 = 0, w1 = 0, t2 = 0, right = 0, cut = 0;
    if (r.method == "birmingham*") {
      t1 = cpu_seconds_of([&] { loc = birmingham(lors, r.n, 0.5); });
      right = 100.0;
    } else {
      MultiOptions o;
      o.sample_size = r.n;
      o.max_distance_mm = r.maxd;
      o.tracers = r.tracers;
      o.max_partners = r.partners;
      if (r.method == "multi-cut") o.refine = Refine::cutpoints;
      MultiSummary s;
      o.threads = 1;
      w1 = seconds_of([&] { t1 = cpu_seconds_of([&] { loc = multi_tracer(lors, o, &s); }); });
      cut = static_cast<double>(s.cutpoints) / static_cast<double>(s.samples);
      o.threads = 2;
      LocationBatch loc2;
      t2 = seconds_of([&] { loc2 = multi_tracer(lors, o); });
      if (!(loc2 == loc)) std::printf("!! results differ between 1 and 2 threads\n");
      right = 100.0 * static_cast<double>(s.samples_by_locations[sc.phases.size()]) /
              static_cast<double>(s.samples);
    }
    const Accuracy a = accuracy(loc, sc);
    const double n = static_cast<double>(lors.size());
    std::printf(
        "%-38s %-11s %5zu %4s %5.1f %3zu %7.0f %9.0f %9s %9s %6.3f %6.3f %6.3f %6.3f %7.1f %6zu\n",
        sc.name.c_str(), r.method.c_str(), r.n,
        r.method == "birmingham*" ? "-"
        : r.partners              ? std::to_string(r.partners).c_str()
                                  : "all",
        r.maxd, r.tracers, cut, n / t1 / 1e3,
        w1 > 0 ? fmt::format("{:.0f}", n / w1 / 1e3).c_str() : "-",
        t2 > 0 ? fmt::format("{:.0f}", n / t2 / 1e3).c_str() : "-", a.rms.x(), a.rms.y(), a.rms.z(),
        a.rms3, right, a.outliers);
    std::fflush(stdout);
  }
  return 0;
}
