// reconstruct/multi/stages.hpp (private) - the stages of one multi-tracer sample, in order:
// lines (sample.cpp) -> cutpoints (pairs.cpp) -> cells and clusters (clusters.cpp) ->
// votes and locations (refine.cpp). Each stage reads and writes the sample's Workspace.
#pragma once

#include <Eigen/Core>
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

/// Cutpoints of the lines' pairs into ws.cx.., ws.ci/cj (pairs tested and cutpoints kept
/// are counted in `summary`); returns their number.
std::size_t make_cutpoints(Workspace& ws, const Lines& lines, const MultiOptions& o,
                           MultiSummary& summary);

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
