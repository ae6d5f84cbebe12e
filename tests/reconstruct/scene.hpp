// tests/reconstruct/scene.hpp - a small, obviously-correct LoR generator for the
// reconstruction tests and benchmark (replaced by the sim module's camera at merge).
//
// Camera: two parallel faces, z = 0 and z = separation, each width x height mm centred on
// x = y = 0. A true LoR is a back-to-back gamma pair emitted isotropically from the tracer
// position at its time, kept when both ends hit a face; each end's (x, y) is then blurred
// by an independent Gaussian of sigma `blur` mm (z stays on the face). A corrupt LoR
// (scatter / random) joins independent uniform points on the two faces. LoR times are a
// Poisson process of `rate` LoRs per ms.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <random>
#include <vector>

#include "peptflow/core/batch.hpp"

namespace peptflow::test {

struct Camera {
  double width = 600.0;       // x extent of a face, mm
  double height = 500.0;      // y extent of a face, mm
  double separation = 600.0;  // z of face 2, mm
  double blur = 4.0;          // per-axis Gaussian blur of each endpoint, mm
};

struct Point3 {
  double x = 0, y = 0, z = 0;
};

/// Generated LoRs and which of them are true (pass through the tracer).
struct Scene {
  LorBatch lors;
  std::vector<char> is_true;
};

/// `count` LoRs at `rate` LoRs/ms from the tracer path `where(t_ms)`, a fraction
/// `corrupt` of them corrupt. `offset` is added to every coordinate afterwards.
inline Scene make_scene(const Camera& cam, const std::function<Point3(double)>& where,
                        std::size_t count, double rate, double corrupt, std::uint64_t seed,
                        Point3 offset = {}) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::exponential_distribution<double> gap(rate);
  const double hw = cam.width / 2, hh = cam.height / 2;
  Scene s;
  s.lors.reserve(count);
  s.is_true.reserve(count);
  double t = 0.0;
  while (s.lors.size() < count) {
    t += gap(rng);
    if (u01(rng) < corrupt) {
      const double x1 = (u01(rng) - 0.5) * cam.width, y1 = (u01(rng) - 0.5) * cam.height;
      const double x2 = (u01(rng) - 0.5) * cam.width, y2 = (u01(rng) - 0.5) * cam.height;
      s.lors.push_back({t, x1 + offset.x, y1 + offset.y, offset.z, x2 + offset.x, y2 + offset.y,
                        cam.separation + offset.z});
      s.is_true.push_back(0);
      continue;
    }
    const Point3 p = where(t);
    for (;;) {  // isotropic direction, until the line hits both faces
      const double cz = 2.0 * u01(rng) - 1.0;
      const double phi = 2.0 * std::numbers::pi * u01(rng);
      const double sz = std::sqrt(std::max(0.0, 1.0 - cz * cz));
      const double dx = sz * std::cos(phi), dy = sz * std::sin(phi), dz = cz;
      if (std::abs(dz) < 1e-9) continue;
      const double s1 = (0.0 - p.z) / dz, s2 = (cam.separation - p.z) / dz;
      const double x1 = p.x + s1 * dx, y1 = p.y + s1 * dy;
      const double x2 = p.x + s2 * dx, y2 = p.y + s2 * dy;
      if (std::abs(x1) > hw || std::abs(y1) > hh || std::abs(x2) > hw || std::abs(y2) > hh)
        continue;
      s.lors.push_back({t, x1 + cam.blur * gauss(rng) + offset.x,
                        y1 + cam.blur * gauss(rng) + offset.y, offset.z,
                        x2 + cam.blur * gauss(rng) + offset.x,
                        y2 + cam.blur * gauss(rng) + offset.y, cam.separation + offset.z});
      s.is_true.push_back(1);
      break;
    }
  }
  return s;
}

/// The standard scene of docs/reconstruction.md: a tracer on a circle of
/// 60 mm diameter (radius 30 mm) in the mid-plane z = 300 mm, 1 rev/s.
inline Point3 standard_circle(double t_ms) {
  const double w = 2.0 * std::numbers::pi / 1000.0;  // rad/ms
  return Point3{30.0 * std::cos(w * t_ms), 30.0 * std::sin(w * t_ms), 300.0};
}

}  // namespace peptflow::test
