// Cells and clusters of one multi-tracer sample: cutpoints binned on a grid of cubic cells,
// 26-connected components of dense cells, split at higher density levels, ranked.
#include <algorithm>
#include <cmath>

#include "reconstruct/multi/stages.hpp"

namespace peptflow::reconstruct::multi_detail {
namespace {

constexpr std::size_t kMaxCandidates = 64;  // clusters refined per sample, at most

template <class T>
void grow(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

inline std::size_t hash_slot(std::uint64_t key, unsigned bits) noexcept {
  return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> (64 - bits));
}

/// Cells of one sample: key -> dense id (0, 1, ... in order of first use) through an
/// open-addressing table kept between samples (generation stamps: no clearing), kept at
/// most half full (doubling), so it stays as small as the number of occupied cells.
class CellGrid {
 public:
  explicit CellGrid(Workspace& ws) : ws_(ws) {
    if (ws_.table.empty()) {
      ws_.table.assign(4096, Slot{});
      ws_.stamp = 0;
    }
    bits_ = 0;
    while ((std::size_t{1} << bits_) < ws_.table.size()) ++bits_;
    if (++ws_.stamp == 0) {  // wrapped: clear once every 2^32 samples
      std::fill(ws_.table.begin(), ws_.table.end(), Slot{});
      ws_.stamp = 1;
    }
    ws_.cell_key.clear();
    ws_.cell_count.clear();
  }

  /// The cells of keys[0, n): ids[k] = the id of keys[k]'s cell (added when absent), and
  /// ws.cell_count counts the keys of each cell. The table and the cells are read through
  /// locals (stores to ids and counts cannot alias them), refreshed when a cell is added.
  void insert(const std::uint64_t* keys, std::size_t n, std::uint32_t* ids) {
    const Slot* table = ws_.table.data();
    std::size_t mask = ws_.table.size() - 1;
    std::uint32_t* count = ws_.cell_count.data();
    const std::uint32_t stamp = ws_.stamp;
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint64_t key = keys[k];
      std::size_t s = hash_slot(key, bits_);
      while (table[s].stamp == stamp && table[s].key != key) s = (s + 1) & mask;
      std::uint32_t id = table[s].id;
      if (table[s].stamp != stamp) {
        id = add(s, key);
        table = ws_.table.data();
        mask = ws_.table.size() - 1;
        count = ws_.cell_count.data();
      }
      ids[k] = id;
      ++count[id];
    }
  }

  /// Id of the cell `key`, or -1.
  std::int64_t find(std::uint64_t key) const {
    const std::size_t mask = ws_.table.size() - 1;
    std::size_t s = hash_slot(key, bits_);
    for (;;) {
      const Slot& c = ws_.table[s];
      if (c.stamp != ws_.stamp) return -1;
      if (c.key == key) return c.id;
      s = (s + 1) & mask;
    }
  }

 private:
  /// Adds cell `key` in the free slot s; returns its id.
  std::uint32_t add(std::size_t s, std::uint64_t key) {
    const auto id = static_cast<std::uint32_t>(ws_.cell_key.size());
    ws_.table[s] = Slot{key, ws_.stamp, id};
    ws_.cell_key.push_back(key);
    ws_.cell_count.push_back(0);
    if (2 * ws_.cell_key.size() > ws_.table.size()) grow();
    return id;
  }

  void grow() {
    ws_.table.assign(2 * ws_.table.size(), Slot{});
    ++bits_;
    ws_.stamp = 1;
    const std::size_t mask = ws_.table.size() - 1;
    for (std::uint32_t id = 0; id < ws_.cell_key.size(); ++id) {
      std::size_t s = hash_slot(ws_.cell_key[id], bits_);
      while (ws_.table[s].stamp == ws_.stamp) s = (s + 1) & mask;
      ws_.table[s] = Slot{ws_.cell_key[id], ws_.stamp, id};
    }
  }

  Workspace& ws_;
  unsigned bits_ = 0;
};

inline void unpack(std::uint64_t key, std::uint64_t& ix, std::uint64_t& iy, std::uint64_t& iz) {
  constexpr std::uint64_t m21 = (std::uint64_t{1} << 21) - 1;
  ix = (key >> 42) & m21;
  iy = (key >> 21) & m21;
  iz = key & m21;
}

/// Cutpoints per cell: ws.ccell (each cutpoint's cell), ws.cell_key, ws.cell_count.
/// Returns the fullest cell's count.
std::uint32_t bin_cells(Workspace& ws, CellGrid& grid, std::size_t ncut) {
  grow(ws.ccell, ncut);
  grid.insert(ws.ckey.data(), ncut, ws.ccell.data());
  std::uint32_t fullest = 0;
  for (std::uint32_t c : ws.cell_count) fullest = std::max(fullest, c);
  return fullest;
}

/// 26-connected components of the cells holding >= `dense` cutpoints: ws.component_size,
/// ws.comp_cells[comp_begin[k], comp_end[k]), ws.cell_component, and the dense neighbours
/// of each dense cell (ws.adj[adj_begin[c], adj_end[c])) for the density levels.
void connect_dense(Workspace& ws, const CellGrid& grid, std::uint32_t dense) {
  const std::size_t ncells = ws.cell_key.size();
  ws.component_size.clear();
  ws.comp_begin.clear();
  ws.comp_end.clear();
  ws.comp_cells.clear();
  ws.adj.clear();
  ws.cell_component.assign(ncells, -1);
  grow(ws.adj_begin, ncells);
  grow(ws.adj_end, ncells);
  for (std::uint32_t c0 = 0; c0 < ncells; ++c0) {
    if (ws.cell_count[c0] < dense || ws.cell_component[c0] >= 0) continue;
    const auto id = static_cast<std::int32_t>(ws.component_size.size());
    std::uint64_t size = 0;
    ws.comp_begin.push_back(ws.comp_cells.size());
    ws.stack.clear();
    ws.stack.push_back(c0);
    ws.cell_component[c0] = id;
    while (!ws.stack.empty()) {
      const std::uint32_t c = ws.stack.back();
      ws.stack.pop_back();
      size += ws.cell_count[c];
      ws.comp_cells.push_back(c);
      // Dense neighbours are recorded (adjacency) for the density levels below.
      ws.adj_begin[c] = static_cast<std::uint32_t>(ws.adj.size());
      std::uint64_t ix, iy, iz;
      unpack(ws.cell_key[c], ix, iy, iz);
      for (std::uint64_t x = ix - 1; x != ix + 2; ++x)
        for (std::uint64_t y = iy - 1; y != iy + 2; ++y)
          for (std::uint64_t z = iz - 1; z != iz + 2; ++z) {
            if (x >= (std::uint64_t{1} << 21) || y >= (std::uint64_t{1} << 21) ||
                z >= (std::uint64_t{1} << 21))
              continue;  // off the grid's edge (unsigned wrap-around included)
            const std::int64_t q = grid.find(cell_key(x, y, z));
            if (q < 0 || static_cast<std::uint32_t>(q) == c) continue;
            const auto qc = static_cast<std::size_t>(q);
            if (ws.cell_count[qc] < dense) continue;
            ws.adj.push_back(static_cast<std::uint32_t>(qc));
            if (ws.cell_component[qc] >= 0) continue;
            ws.cell_component[qc] = id;
            ws.stack.push_back(static_cast<std::uint32_t>(qc));
          }
      ws.adj_end[c] = static_cast<std::uint32_t>(ws.adj.size());
    }
    ws.comp_end.push_back(ws.comp_cells.size());
    ws.component_size.push_back(size);
  }
}

/// The pieces of component w (cells comp_cells[cb, ce)) among its cells holding >= level
/// cutpoints, connected through the dense adjacency: ws.sub_size, ws.sub_cells
/// [sub_begin[p], sub_begin[p + 1]).
void pieces_at_level(Workspace& ws, std::size_t w, std::size_t cb, std::size_t ce,
                     std::uint32_t level) {
  for (std::size_t k = cb; k < ce; ++k) ws.cell_sub[ws.comp_cells[k]] = -1;
  ws.sub_cells.clear();
  ws.sub_begin.clear();
  ws.sub_size.clear();
  for (std::size_t k = cb; k < ce; ++k) {
    const std::uint32_t c0 = ws.comp_cells[k];
    if (ws.cell_count[c0] < level || ws.cell_sub[c0] >= 0) continue;
    const auto sid = static_cast<std::int32_t>(ws.sub_size.size());
    ws.sub_begin.push_back(ws.sub_cells.size());
    std::uint64_t size = 0;
    ws.stack.clear();
    ws.stack.push_back(c0);
    ws.cell_sub[c0] = sid;
    while (!ws.stack.empty()) {
      const std::uint32_t c = ws.stack.back();
      ws.stack.pop_back();
      size += ws.cell_count[c];
      ws.sub_cells.push_back(c);
      for (std::uint32_t e = ws.adj_begin[c]; e < ws.adj_end[c]; ++e) {
        const std::uint32_t q = ws.adj[e];
        if (ws.cell_component[q] != static_cast<std::int32_t>(w) || ws.cell_count[q] < level ||
            ws.cell_sub[q] >= 0)
          continue;
        ws.cell_sub[q] = sid;
        ws.stack.push_back(q);
      }
    }
    ws.sub_size.push_back(size);
  }
  ws.sub_begin.push_back(ws.sub_cells.size());
}

/// Density levels (HDBSCAN-like): a cluster that falls apart into two or more substantial
/// pieces at a higher density (split_levels x its own fullest cell) is replaced by the
/// pieces, which are examined in turn. Over-splitting is harmless: the pieces of one tracer
/// refine to the same point and merge (merge_distance_mm); a weak tracer next to a strong
/// one is kept because the base level is low.
void split_component(Workspace& ws, std::size_t w, std::uint32_t dense, const MultiOptions& o) {
  const std::size_t cb = ws.comp_begin[w], ce = ws.comp_end[w];
  std::uint32_t peak = 0;
  for (std::size_t k = cb; k < ce; ++k) peak = std::max(peak, ws.cell_count[ws.comp_cells[k]]);
  for (double f : o.split_levels) {
    const auto level = std::max<std::uint32_t>(
        dense + 1, static_cast<std::uint32_t>(std::ceil(f * static_cast<double>(peak))));
    pieces_at_level(ws, w, cb, ce, level);
    if (ws.sub_size.size() < 2) continue;
    std::uint64_t biggest = 0;
    for (auto sz : ws.sub_size) biggest = std::max(biggest, sz);
    const auto substantial = std::max<std::uint64_t>(
        o.min_cluster_cutpoints,
        static_cast<std::uint64_t>(std::ceil(o.cluster_fraction * static_cast<double>(biggest))));
    std::size_t pieces = 0;
    for (auto sz : ws.sub_size) pieces += sz >= substantial;
    if (pieces < 2) continue;
    // Split: the substantial pieces become components; the rest of w is dropped.
    for (std::size_t k = cb; k < ce; ++k) ws.cell_component[ws.comp_cells[k]] = -1;
    ws.component_size[w] = 0;
    for (std::size_t p = 0; p < ws.sub_size.size(); ++p) {
      if (ws.sub_size[p] < substantial) continue;
      const auto id = static_cast<std::int32_t>(ws.component_size.size());
      ws.comp_begin.push_back(ws.comp_cells.size());
      for (std::size_t k = ws.sub_begin[p]; k < ws.sub_begin[p + 1]; ++k) {
        ws.comp_cells.push_back(ws.sub_cells[k]);
        ws.cell_component[ws.sub_cells[k]] = id;
      }
      ws.comp_end.push_back(ws.comp_cells.size());
      ws.component_size.push_back(ws.sub_size[p]);
    }
    break;
  }
}

/// Components with enough cutpoints, most first (ties by discovery order: deterministic),
/// at most kMaxCandidates; ws.cell_component becomes each cell's candidate rank or -1.
std::size_t rank_candidates(Workspace& ws, const MultiOptions& o) {
  std::uint64_t largest = 0;
  for (auto s : ws.component_size) largest = std::max(largest, s);
  const auto min_size = std::max<std::uint64_t>(
      o.min_cluster_cutpoints,
      static_cast<std::uint64_t>(std::ceil(o.cluster_fraction * static_cast<double>(largest))));
  ws.candidates.clear();
  for (std::size_t c = 0; c < ws.component_size.size(); ++c)
    if (ws.component_size[c] >= min_size) ws.candidates.push_back(static_cast<std::uint32_t>(c));
  // Most cutpoints first; ties by discovery order (deterministic).
  std::stable_sort(ws.candidates.begin(), ws.candidates.end(),
                   [&](std::uint32_t a, std::uint32_t b) {
                     return ws.component_size[a] > ws.component_size[b];
                   });
  if (ws.candidates.size() > kMaxCandidates) ws.candidates.resize(kMaxCandidates);
  const std::size_t nc = ws.candidates.size();
  ws.component_rank.assign(ws.component_size.size(), -1);
  for (std::size_t r = 0; r < nc; ++r)
    ws.component_rank[ws.candidates[r]] = static_cast<std::int32_t>(r);
  // Cluster rank of each cell (-1: not in a candidate cluster).
  for (std::int32_t& c : ws.cell_component)
    c = c >= 0 ? ws.component_rank[static_cast<std::size_t>(c)] : -1;
  return nc;
}

}  // namespace

std::size_t find_clusters(Workspace& ws, std::size_t ncut, const MultiOptions& o) {
  CellGrid grid(ws);
  const std::uint32_t fullest = bin_cells(ws, grid, ncut);
  const auto dense = std::max<std::uint32_t>(
      static_cast<std::uint32_t>(o.min_cell_points),
      static_cast<std::uint32_t>(std::ceil(o.cell_fraction * static_cast<double>(fullest))));
  connect_dense(ws, grid, dense);
  grow(ws.cell_sub, ws.cell_key.size());
  for (std::size_t w = 0; w < ws.component_size.size(); ++w)
    if (ws.component_size[w] >= 2 * o.min_cluster_cutpoints) split_component(ws, w, dense, o);
  return rank_candidates(ws, o);
}

}  // namespace peptflow::reconstruct::multi_detail
