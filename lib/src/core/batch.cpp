#include "peptflow/core/batch.hpp"

namespace peptflow {

std::string_view extra_column_unit(std::string_view name) noexcept {
  if (name == "tracer" || name == "n_used") return "1";
  if (name == "vx" || name == "vy" || name == "vz" || name == "speed") return "mm/ms";
  if (name == "error" || name == "radius") return "mm";
  if (name == "tof_dt") return "ms";
  return "";
}

}  // namespace peptflow
