// apps/peptflow/read_flags.hpp - input flags of one reader shared by several commands.
#pragma once

#include <boost/program_options.hpp>
#include <string>

#include "peptflow/io/reader.hpp"

namespace peptflow::cli {

/// --modular-tick-ms and --modular-geometry (Birmingham modular camera files).
struct ModularFlags {
  double tick_ms = 0;
  std::string geometry;
};

/// Adds the modular-camera flags to `desc`, stored in `flags`.
void add_modular_flags(boost::program_options::options_description& desc, ModularFlags& flags);

/// options.modular from the flags: the tick, and the geometry file if one was given
/// (`pept` names the example set-up of docs/formats-modular.md). Throws InputError for a
/// bad geometry file; missing values are reported by the reader when a file needs them.
void apply_modular_flags(const ModularFlags& flags, io::ReadOptions& options);

}  // namespace peptflow::cli
