// Private: the robust method's choice of its last IRLS round's Tukey constant, one rule for
// the classic kernel (kernel.cpp) and the time-of-flight fit (tof.cpp), each of which gives
// its own estimate of the point's variance.
#pragma once

#include "peptflow/reconstruct/birmingham.hpp"

namespace peptflow::reconstruct::detail {

/// The squared tuning constant of the last IRLS round: tukey_c, or tukey_c_efficient when
/// `variance(cut2)`, the sandwich estimate of the point's variance with the cut
/// cut2 = c^2 sigma^2, is smaller with it (a data-dependent tuning constant: the efficient
/// one where few corrupt lines lie near the tracer). tukey_c_efficient = 0: tukey_c.
/// Always inlined: the classic kernel calls it from entry points compiled for several ISA
/// levels (kernel.cpp, PEPTFLOW_DISPATCH), whose vector passes must stay at that level.
template <class Variance>
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
inline double
last_round_c2(const BirminghamOptions& o, double sigma, Variance&& variance) {
  const double c2 = o.tukey_c * o.tukey_c;
  if (!(o.tukey_c_efficient > 0.0)) return c2;
  const double e2 = o.tukey_c_efficient * o.tukey_c_efficient, s2 = sigma * sigma;
  const double v = variance(c2 * s2);
  return variance(e2 * s2) < v ? e2 : c2;
}

/// Whether IRLS round `round` (0 or 1) picks its constant with last_round_c2: the round
/// whose scale is final (the second, or the only one with a fixed robust_sigma_mm).
inline bool picks_tukey_c(const BirminghamOptions& o, int round) {
  return round == 1 || o.robust_sigma_mm > 0.0;
}

}  // namespace peptflow::reconstruct::detail
