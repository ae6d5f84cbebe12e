// One sample: lines -> cutpoints -> dense cells -> clusters -> locations (stages.hpp).
#include "reconstruct/multi/sample.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "reconstruct/multi/stages.hpp"

namespace peptflow::reconstruct::multi_detail {
namespace {

template <class T>
void grow(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

/// Lines of the sample: checked (false if any value is not finite), centred on the mean of
/// the endpoints' midpoints, as a point (closest to the centre) and a unit direction, in
/// double (fits) and float (pair kernel); LoRs shorter than min_lor_length_mm are left out.
bool prepare_lines(LorView lors, const SampleRows& rows, const MultiOptions& o, Workspace& ws,
                   Lines& lines, MultiSummary& summary) {
  const std::size_t n = rows.count;
  Eigen::Vector3d& ref = lines.ref;
  double* lo = lines.lo;
  double* hi = lines.hi;
  ref.setZero();
  for (int c = 0; c < 3; ++c) {
    lo[c] = std::numeric_limits<double>::infinity();
    hi[c] = -lo[c];
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double* r = lors.data() + (rows.first + k * rows.stride) * 7;
    for (int c = 0; c < 7; ++c)
      if (!std::isfinite(r[c])) {
        ++summary.samples_non_finite;
        return false;
      }
    for (int c = 0; c < 3; ++c) {
      ref(c) += 0.5 * (r[1 + c] + r[4 + c]);
      lo[c] = std::min({lo[c], r[1 + c], r[4 + c]});
      hi[c] = std::max({hi[c], r[1 + c], r[4 + c]});
    }
  }
  if (n > 0) ref /= static_cast<double>(n);
  for (auto* v : {&ws.px, &ws.py, &ws.pz, &ws.ux, &ws.uy, &ws.uz, &ws.t}) grow(*v, n);
  for (auto* v : {&ws.fpx, &ws.fpy, &ws.fpz, &ws.fux, &ws.fuy, &ws.fuz}) grow(*v, n);
  std::size_t m = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double* r = lors.data() + (rows.first + k * rows.stride) * 7;
    const Eigen::Vector3d a(r[1] - ref.x(), r[2] - ref.y(), r[3] - ref.z());
    const Eigen::Vector3d d(r[4] - r[1], r[5] - r[2], r[6] - r[3]);
    const double len = d.norm();
    if (!(len >= o.min_lor_length_mm)) {
      ++summary.zero_length_lors;
      continue;
    }
    const Eigen::Vector3d u = d / len;
    const Eigen::Vector3d p = a - u * u.dot(a);  // the line's point closest to `ref`
    ws.px[m] = p.x(), ws.py[m] = p.y(), ws.pz[m] = p.z();
    ws.ux[m] = u.x(), ws.uy[m] = u.y(), ws.uz[m] = u.z();
    ws.fpx[m] = static_cast<float>(p.x()), ws.fpy[m] = static_cast<float>(p.y());
    ws.fpz[m] = static_cast<float>(p.z());
    ws.fux[m] = static_cast<float>(u.x()), ws.fuy[m] = static_cast<float>(u.y());
    ws.fuz[m] = static_cast<float>(u.z());
    ws.t[m] = r[0];
    ++m;
  }
  lines.m = m;
  return true;
}

}  // namespace

void process_sample(LorView lors, const SampleRows& rows, const MultiOptions& o, Workspace& ws,
                    std::vector<Found>& out, MultiSummary& summary) {
  ++summary.samples;
  Lines lines;
  if (!prepare_lines(lors, rows, o, ws, lines, summary)) {
    ++summary.samples_without_cluster;
    ++summary.samples_by_locations[0];
    return;
  }
  const std::size_t ncut = make_cutpoints(ws, lines, o, summary);
  const std::size_t nc = find_clusters(ws, ncut, o);
  summary.clusters_found += nc;
  locate_clusters(ws, lines, ncut, nc, o, summary);
  const std::size_t first_out = out.size();
  out.insert(out.end(), ws.found.begin(), ws.found.end());
  // Keep cluster rank as tie-break: stable sort by time.
  std::stable_sort(out.begin() + static_cast<std::ptrdiff_t>(first_out), out.end(),
                   [](const Found& a, const Found& b) { return a.t < b.t; });
  summary.locations += ws.found.size();
  if (ws.found.empty()) ++summary.samples_without_cluster;
  ++summary.samples_by_locations[std::min<std::size_t>(ws.found.size(), 7)];
}

}  // namespace peptflow::reconstruct::multi_detail
