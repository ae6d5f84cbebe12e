// tests/reconstruct/reference.hpp - a plain, obviously-correct Birmingham method in long
// double, written straight from pept's C extension (birmingham_method_ext.c): the
// reference the fast kernel is tested against. No vectorisation, no tricks.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace peptflow::test {

struct ReferenceResult {
  bool valid = false;
  long double t = 0, x = 0, y = 0, z = 0, error = 0;
  std::size_t n_used = 0;
};

/// The Birmingham method on `count` rows (t, x1, y1, z1, x2, y2, z2). Lines shorter than
/// `min_len` are dropped first; the final set has floor(n * fopt) lines.
inline ReferenceResult reference_birmingham(const double* rows, std::size_t count, double fopt,
                                            double factor = 1.5, double min_len = 1e-6) {
  using LD = long double;
  struct Line {
    LD t, px, py, pz, dx, dy, dz;
  };
  std::vector<Line> lines;
  // Centre on the first endpoint (only to keep long double comfortable at large offsets).
  const LD ox = count ? rows[1] : 0, oy = count ? rows[2] : 0, oz = count ? rows[3] : 0;
  for (std::size_t i = 0; i < count; ++i) {
    const double* r = rows + 7 * i;
    const LD ux = LD(r[4]) - LD(r[1]), uy = LD(r[5]) - LD(r[2]), uz = LD(r[6]) - LD(r[3]);
    const LD len = std::sqrt(ux * ux + uy * uy + uz * uz);
    if (!(len > min_len)) continue;
    lines.push_back(
        {LD(r[0]), LD(r[1]) - ox, LD(r[2]) - oy, LD(r[3]) - oz, ux / len, uy / len, uz / len});
  }
  const std::size_t n = lines.size();
  const auto nfin = static_cast<std::size_t>(static_cast<double>(n) * fopt);
  ReferenceResult res;
  if (nfin < 2) return res;
  std::vector<int> use(n, 1);
  std::vector<LD> dev(n, 0);
  std::size_t nused = n;
  LD x = 0, y = 0, z = 0, error = 0, avtime = 0;
  for (;;) {
    // calculate(): the point minimising the sum of squared distances of the used lines.
    LD A[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, b[3] = {0, 0, 0};
    for (std::size_t i = 0; i < n; ++i) {
      if (!use[i]) continue;
      const Line& l = lines[i];
      const LD d[3] = {l.dx, l.dy, l.dz}, p[3] = {l.px, l.py, l.pz};
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          const LD proj = (r == c ? 1.0L : 0.0L) - d[r] * d[c];
          A[r][c] += proj;
          b[r] += proj * p[c];
        }
    }
    auto det3 = [](const LD M[3][3]) {
      return M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
             M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
             M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
    };
    const LD det = det3(A);
    if (det == 0) return res;
    LD sol[3];
    for (int k = 0; k < 3; ++k) {  // Cramer's rule
      LD M[3][3];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) M[r][c] = (c == k) ? b[r] : A[r][c];
      sol[k] = det3(M) / det;
    }
    x = sol[0];
    y = sol[1];
    z = sol[2];
    error = 0;
    avtime = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Line& l = lines[i];
      const LD vx = x - l.px, vy = y - l.py, vz = z - l.pz;
      // |v x d|^2: squared distance of (x, y, z) from the line.
      const LD cx = vy * l.dz - vz * l.dy, cy = vz * l.dx - vx * l.dz, cz = vx * l.dy - vy * l.dx;
      dev[i] = cx * cx + cy * cy + cz * cz;
      if (use[i]) {
        error += dev[i];
        avtime += l.t;
      }
    }
    error = std::sqrt(error / LD(nused));
    avtime = avtime / LD(nused);
    if (nused == nfin) break;
    const std::size_t nprev = nused;
    nused = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (std::sqrt(dev[i]) > LD(factor) * error) {
        use[i] = 0;
      } else {
        use[i] = 1;
        ++nused;
      }
    }
    while (nused < nfin) {  // too few: restore the closest unused line
      std::size_t imin = n;
      LD dmin = std::numeric_limits<LD>::infinity();
      for (std::size_t i = 0; i < n; ++i)
        if (!use[i] && dev[i] < dmin) {
          dmin = dev[i];
          imin = i;
        }
      use[imin] = 1;
      ++nused;
    }
    while (nused >= nprev) {  // none removed: remove the furthest used line
      std::size_t imax = n;
      LD dmax = -1;
      for (std::size_t i = 0; i < n; ++i)
        if (use[i] && dev[i] > dmax) {
          dmax = dev[i];
          imax = i;
        }
      use[imax] = 0;
      --nused;
    }
  }
  res.valid = true;
  res.t = avtime;
  res.x = x + ox;
  res.y = y + oy;
  res.z = z + oz;
  res.error = error;
  res.n_used = nused;
  return res;
}

}  // namespace peptflow::test
