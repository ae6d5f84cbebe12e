// reconstruct/multi/stages.hpp (private) - the stages of one multi-tracer sample, in order:
// lines (sample.cpp) -> cutpoints (pairs.cpp) -> cells and clusters (clusters.cpp) ->
// votes and locations (refine.cpp). Each stage reads and writes the sample's Workspace.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "reconstruct/multi/sample.hpp"

namespace peptflow::reconstruct::multi_detail {

/// The sample's lines after the first stage: `m` lines in ws.px.. (centred on `ref`, mm,
/// camera frame) and the bounding box [lo, hi] of their endpoints (camera frame).
struct Lines {
  std::size_t m = 0;
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  double lo[3] = {0, 0, 0};
  double hi[3] = {0, 0, 0};
};

/// Packs integer cell coordinates (each in [0, 2^21)) into one key.
inline std::uint64_t cell_key(std::uint64_t ix, std::uint64_t iy, std::uint64_t iz) noexcept {
  return (ix << 42) | (iy << 21) | iz;
}

/// Cells are indexed by truncation of a positive offset coordinate (floor without libm);
/// cutpoints beyond +-2^20 cells (only possible without a field of view) share the edge.
constexpr double kCellOffset = 1 << 20;
/// Cell index along one axis of the centred coordinate v (mm); inv_h = 1 / cell_mm.
inline std::uint64_t cell_index(float v, double inv_h) noexcept {
  return static_cast<std::uint64_t>(
      std::clamp(static_cast<double>(v) * inv_h + kCellOffset, 0.0, 2.0 * kCellOffset - 1));
}

/// Which clone of the vectorised kernels runs: the best the processor supports, or the
/// portable 4-lane baseline (tests compare the two: they must agree bit for bit).
enum class Kernels { best, baseline };

/// Cutpoints of the lines' pairs into ws.cx.., ws.ci/cj and their cells' keys ws.ckey
/// (pairs tested and cutpoints kept are counted in `summary`); returns their number.
/// Reads the lines' float copies ws.fpx.. (m of them; the arrays are grown and padded).
std::size_t make_cutpoints(Workspace& ws, const Lines& lines, const MultiOptions& o,
                           MultiSummary& summary, Kernels kernels = Kernels::best);

/// Bins the `ncut` cutpoints into cells, finds the clusters of dense cells, splits them at
/// the density levels and ranks the candidates (most cutpoints first, at most 64):
/// ws.candidates, and ws.cell_component holds each cell's candidate rank or -1. Returns
/// the number of candidates.
std::size_t find_clusters(Workspace& ws, std::size_t ncut, const MultiOptions& o);

/// Each candidate's location (refined, merged with its neighbours, at most `tracers`) into
/// ws.found; clusters that fail, merge or are dropped are counted in `summary`.
void locate_clusters(Workspace& ws, const Lines& lines, std::size_t ncut, std::size_t nc,
                     const MultiOptions& o, MultiSummary& summary);

}  // namespace peptflow::reconstruct::multi_detail
