#include "read_flags.hpp"

#include "peptflow/io/modular.hpp"

namespace peptflow::cli {

void add_modular_flags(boost::program_options::options_description& desc, ModularFlags& flags) {
  namespace po = boost::program_options;
  desc.add_options()("modular-tick-ms", po::value(&flags.tick_ms),
                     "modular camera: length of one time tick (ms); required for such files")(
      "modular-geometry", po::value(&flags.geometry),
      "modular camera: geometry file (bucket ox oy oz ux uy uz vx vy vz per line), or 'pept' "
      "for the example set-up of pept's decoder; required for such files");
}

void apply_modular_flags(const ModularFlags& flags, io::ReadOptions& options) {
  options.modular.tick_ms = flags.tick_ms;
  if (flags.geometry == "pept")
    options.modular.buckets = io::modular_pept_geometry();
  else if (!flags.geometry.empty())
    options.modular.buckets = io::read_modular_geometry(flags.geometry);
}

}  // namespace peptflow::cli
