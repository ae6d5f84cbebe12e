// lib/src/track/lanes.hpp - two doubles in the lanes of one vector (private).
//
// SSE2 on x86-64, NEON on AArch64; GCC and Clang lower the type to scalar code elsewhere.
// Each arithmetic operation acts on each lane exactly as the scalar operation would, so a
// computation done in lanes gives, lane by lane, the bits of the scalar one with the same
// operations in the same order (what the tracking chain relies on to stay bit-identical).
#pragma once

namespace peptflow::track::detail {

using Lanes2 = double __attribute__((vector_size(16)));

}  // namespace peptflow::track::detail
