// peptflow/grid/partial.hpp - mergeable partial results: binned sums with their provenance.
//
// A partial result holds, per size class, the raw sums of a BinnedClass (the total grid and
// every time block, CellSums of every cell, the totals, the time line) as text that round-trips
// every double exactly. Partials of the same experiment layout add up (merge_partials): the
// classes are matched by name, the grids added cell by cell and block by block, so binning the
// recordings of a class separately and merging gives the grid of one run over all of them, to
// floating-point rounding (the sums are the same, added in another order). The time lines must
// be the same for the blocks to line up (give [time] begin/end in each experiment file).
//
// Text format "peptflow-partial 1": one record a line, `key value...`; names and provenance
// as JSON strings. Parse errors name the source and the line. No file access here: the CLI
// reads and writes the files (atomically).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "peptflow/grid/eulerian.hpp"

namespace peptflow::grid {

struct PartialClass {
  std::string name;
  double mass_kg = 0.0;
  BinnedClass binned;
};

struct Partial {
  std::vector<std::string> provenance;  ///< where each part came from (config, data, version)
  std::vector<PartialClass> classes;
};

/// The text form of `p` (exact: doubles in their shortest round-trip form).
std::string partial_to_text(const Partial& p);

/// Parses partial_to_text's output. Throws InputError naming `source` and the line.
Partial partial_from_text(const std::string& text, const std::string& source);

/// Adds `b` into `a`: the same classes (by name, same order), masses, grid layouts and time
/// lines, or an Error naming the first difference (`what_b` names b in the message).
void merge_partials(Partial& a, const Partial& b, const std::string& what_b);

}  // namespace peptflow::grid
