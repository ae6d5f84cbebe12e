// Time-of-flight columns for simulated LoRs (sim/tof.hpp).
#include "peptflow/sim/tof.hpp"

#include <fmt/format.h>

#include <cmath>

#include "peptflow/core/error.hpp"
#include "peptflow/core/tof.hpp"
#include "peptflow/sim/camera.hpp"
#include "peptflow/sim/random.hpp"

namespace peptflow::sim {

void TofOptions::validate() const {
  if (!(fwhm_ps > 0.0 && fwhm_ps <= 1e6))
    throw OptionError("fwhm_ps", fmt::format("must be in (0, 10^6] ps, not {}", fwhm_ps));
}

void add_time_of_flight(LorBatch& lors, const Scene& scene, const TofOptions& options,
                        std::uint64_t first_row) {
  options.validate();
  const ExtraColumn* origin = lors.find_extra("origin");
  if (!origin)
    throw OptionError("origin",
                      "the LoRs have no origin column (the simulator's): which "
                      "tracer made each LoR is needed for its time of flight");
  const std::vector<double> from = origin->values;  // add_extra may move the columns
  std::vector<double>& dt = lors.extras()[lors.add_extra(std::string(kTofColumn))].values;
  const double sigma_ms = options.fwhm_ps * kSigmaPerFwhm * kMsPerPs;
  const double tracers = static_cast<double>(scene.tracers.size());
  for (std::size_t i = 0; i < lors.size(); ++i) {
    const auto r = lors.row(i);
    const Eigen::Vector3d p1(r[1], r[2], r[3]), p2(r[4], r[5], r[6]);
    const double len = (p2 - p1).norm();
    // Stream 2^63 + row: never one of the simulator's own streams (its time slices).
    Rng g(options.seed, (std::uint64_t{1} << 63) + first_row + i);
    double s1 = 0.5 * len;  // distance of the annihilation from end 1 (mm)
    const double k = std::abs(from[i]);
    if (k > 0.0) {
      if (k != std::floor(k) || k > tracers)
        throw OptionError("origin", fmt::format("row {}: origin {} names no tracer of the scene",
                                                first_row + i, from[i]));
      const Eigen::Vector3d p =
          position_at(scene.tracers[static_cast<std::size_t>(k) - 1].motion, r[0]);
      if (len > 0.0) s1 = (p - p1).dot(p2 - p1) / len;
    } else {
      s1 = len * g.uniform();
    }
    // t2 - t1 = (distance to end 2 - distance to end 1) / c.
    dt[i] = (len - 2.0 * s1) / kLightMmPerMs + sigma_ms * g.normal();
  }
}

}  // namespace peptflow::sim
