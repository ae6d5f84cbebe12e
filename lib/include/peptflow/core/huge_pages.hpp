// Internal (peptflow::detail, not part of the API): asking Linux for transparent huge pages on a
// large buffer before it is touched.
//
// A buffer's first touch costs one page fault per 4 KiB page, and on virtual machines a
// fault is expensive (about 10 us measured on the development machine: 10^5 faults are a
// second). With THP in "madvise" mode (Debian's default) MADV_HUGEPAGE lets the kernel back
// the buffer's 2 MiB-aligned interior with huge pages: one fault per 2 MiB. Only advice: the
// contents and every result are the same with or without it, and where THP is off (or not
// Linux) nothing happens.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace peptflow::detail {

/// Advises huge pages for the whole 2 MiB pages inside [data, data + bytes).
inline void advise_huge_pages(void* data, std::size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t last = (begin + bytes) & ~(kHuge - 1);
  if (last > first) (void)madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

/// Grows `v`'s capacity to at least `n` elements (at least doubling it) with huge pages
/// advised for a large buffer before anything touches it: the elements `v` holds move into
/// the new memory after the advice (moved first, their copies would fault it in 4 KiB
/// pages).
template <class T>
void reserve_with_huge_pages(std::vector<T>& v, std::size_t n) {
  if (n <= v.capacity()) return;
  const std::size_t capacity = std::max(n, 2 * v.capacity());
  if (capacity * sizeof(T) < (std::size_t{4} << 20)) {
    v.reserve(capacity);
    return;
  }
  std::vector<T> grown;
  grown.reserve(capacity);
  advise_huge_pages(grown.data(), grown.capacity() * sizeof(T));
  grown.insert(grown.end(), std::make_move_iterator(v.begin()), std::make_move_iterator(v.end()));
  v.swap(grown);
}

}  // namespace peptflow::detail
