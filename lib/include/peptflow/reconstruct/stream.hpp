// peptflow/reconstruct/stream.hpp - the Birmingham method over a LoR stream.
//
// Reads LoRs chunk by chunk (BirminghamOptions::chunk_rows per call), keeps the tail of
// each chunk that belongs to a sample not yet complete, and writes the locations of every
// complete sample in sample order. The samples, and so the output, are exactly those of
// birmingham() on the whole recording in memory, for every chunk size and thread count.
// Memory: one chunk plus one sample (or time window) of LoRs, plus the chunk's locations.
#pragma once

#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/reconstruct/birmingham.hpp"

namespace peptflow::reconstruct {

/// Reconstructs every sample of `reader` into `writer`. At the end it stores the summary
/// as writer attributes (`reconstruct_samples`, `reconstruct_locations`,
/// `reconstruct_rejected_<reason>`, `reconstruct_zero_length_lors`,
/// `reconstruct_options`) but does not commit: the caller commits once satisfied.
/// Throws OptionError for invalid options and whatever the reader/writer throw; for
/// time windows, InputError when times decrease or are not finite.
ReconstructSummary reconstruct_stream(io::LorReader& reader, io::LocationWriter& writer,
                                      const BirminghamOptions& options);

}  // namespace peptflow::reconstruct
