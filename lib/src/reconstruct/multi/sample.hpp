// reconstruct/multi/sample.hpp (private) - one sample of the multi-tracer reconstruction.
//
// The workspace owns every buffer a sample needs and only grows, so the hot loop does not
// allocate once the largest sample has been seen. One workspace per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "peptflow/core/batch.hpp"
#include "peptflow/reconstruct/multi.hpp"

namespace peptflow::reconstruct::multi_detail {

/// Which rows of the batch form a sample: first, first + stride, ... (count rows).
struct SampleRows {
  std::size_t first = 0;
  std::size_t count = 0;
  std::size_t stride = 1;
};

/// One location before it becomes a row.
struct Found {
  double t, x, y, z, error;
  std::size_t n_used;
  std::size_t cutpoints;  ///< cutpoints of its cluster (ranks clusters)
  std::size_t cluster;    ///< 0, 1, ... within the sample, by decreasing cutpoints
};

/// A slot of the cell hash table.
struct Slot {
  std::uint64_t key = 0;
  std::uint32_t stamp = 0;  ///< equals Workspace::stamp when the slot is in use
  std::uint32_t id = 0;     ///< the cell's dense id in this sample
};

struct Workspace {
  // Lines, centred on `ref` (double for the fits, float for the pair kernel).
  std::vector<double> px, py, pz, ux, uy, uz, t;
  std::vector<float> fpx, fpy, fpz, fux, fuy, fuz;
  // Cutpoints (centred), the lines that made them, their cell.
  std::vector<float> cx, cy, cz;
  std::vector<std::uint16_t> ci, cj;
  std::vector<std::uint64_t> ckey;   ///< cell key of each cutpoint (stages.hpp: cell_key)
  std::vector<std::uint32_t> ccell;  ///< cell id of each cutpoint
  std::vector<std::int16_t> ccluster;
  // Cell hash (open addressing, generation stamps: no clearing per sample).
  std::vector<Slot> table;
  std::uint32_t stamp = 0;
  // Cells of the sample by dense id.
  std::vector<std::uint64_t> cell_key;
  std::vector<std::uint32_t> cell_count;
  std::vector<std::int32_t> cell_component;
  std::vector<std::uint32_t> adj, adj_begin, adj_end;  ///< dense neighbours of dense cells
  std::vector<std::uint32_t> comp_cells;               ///< cells of component k:
  std::vector<std::size_t> comp_begin, comp_end;       ///< comp_cells[begin[k], end[k])
  std::vector<std::int32_t> cell_sub;                  ///< density levels: piece of a cell
  std::vector<std::uint32_t> sub_cells;
  std::vector<std::size_t> sub_begin;
  std::vector<std::uint64_t> sub_size;
  std::vector<std::uint32_t> stack;
  std::vector<std::uint64_t> component_size;
  std::vector<std::int32_t> component_rank;
  std::vector<std::uint32_t> candidates;
  // Refinement.
  std::vector<std::uint32_t> votes;
  std::vector<std::uint32_t> selected, kept;
  std::vector<std::int32_t> line_owner;  ///< kept location whose fit used the line, or -1
  std::vector<Found> found;
};

/// Locations of one sample, appended to `out` (sorted by time then cluster); counts go to
/// `summary` (samples, cutpoints, clusters...).
void process_sample(LorView lors, const SampleRows& rows, const MultiOptions& options,
                    Workspace& ws, std::vector<Found>& out, MultiSummary& summary);

/// Cuts `lors` into samples. `final`: no more LoRs follow (the last time window is then
/// complete). Count samples start at row 0 and every sample_size - overlap rows; only
/// complete ones. Time windows are k = k_next, k_next + 1, ... starting at
/// t0 + k (window - overlap); a window is complete when a row at or after its end exists
/// or `final`. On return `k_next` is the first window not cut and `next_keep` the first
/// row that any later sample may use (rows before it can be dropped by a stream).
std::vector<SampleRows> cut_samples(LorView lors, const MultiOptions& options, bool final,
                                    double t0, std::uint64_t& k_next, std::size_t& next_keep);

}  // namespace peptflow::reconstruct::multi_detail
