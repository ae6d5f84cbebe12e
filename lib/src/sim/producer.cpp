// The simulator's threaded mode: slices generated ahead of the consumer (producer.hpp).
#include "producer.hpp"

#include <algorithm>
#include <cstring>
#include <memory>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace peptflow::sim::detail {

void generate_slice(Generator& g, const Model& model, std::uint64_t seed, std::uint64_t s,
                    SliceRows& out) {
  out.core.clear();
  out.origin.clear();
  out.tried.clear();
  out.true_lors = out.scattered_lors = out.random_lors = 0;
  g.begin_slice(seed, s);
  out.slice_start = static_cast<double>(s) * model.slice_ms;
  const double end = static_cast<double>(s + 1) * model.slice_ms;
  const double inv_rate = 1.0 / model.candidate_rate;
  double time = out.slice_start;
  Row row;
  std::uint32_t tried = 0;
  for (;;) {
    time += g.rng.exponential() * inv_rate;
    if (time >= end) break;
    ++tried;
    if (!g.candidate(time, row)) continue;
    out.core.insert(out.core.end(), row.v, row.v + 7);
    out.origin.push_back(row.origin);
    out.tried.push_back(tried);
    if (row.origin > 0.0)
      ++out.true_lors;
    else if (row.origin < 0.0)
      ++out.scattered_lors;
    else
      ++out.random_lors;
  }
  out.candidates = tried;
}

namespace {

/// Copies `bytes` from `src` to `dst` with non-temporal (streaming) stores where the CPU has
/// them: the destination's lines go to memory without being read first. The caller must
/// fence (publish_slice) before another thread may read them.
void stream_copy(void* dst, const void* src, std::size_t bytes) {
#if defined(__SSE2__)
  auto* d = static_cast<unsigned char*>(dst);
  const auto* s = static_cast<const unsigned char*>(src);
  const std::size_t head = (16 - reinterpret_cast<std::uintptr_t>(d) % 16) % 16;
  if (head >= bytes) {
    std::memcpy(d, s, bytes);
    return;
  }
  std::memcpy(d, s, head);
  d += head, s += head, bytes -= head;
  for (; bytes >= 16; bytes -= 16, d += 16, s += 16)
    _mm_stream_si128(reinterpret_cast<__m128i*>(d),
                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(s)));
  std::memcpy(d, s, bytes);
#else
  std::memcpy(dst, src, bytes);
#endif
}

template <class T>
void stream_vector(std::vector<T>& dst, const std::vector<T>& src) {
  dst.resize(src.size());  // no writes when it shrinks: the slot keeps its largest size
  if (!src.empty()) stream_copy(dst.data(), src.data(), src.size() * sizeof(T));
}

}  // namespace

void publish_slice(const SliceRows& staged, SliceRows& out) {
  stream_vector(out.core, staged.core);
  stream_vector(out.origin, staged.origin);
  stream_vector(out.tried, staged.tried);
  out.candidates = staged.candidates;
  out.true_lors = staged.true_lors;
  out.scattered_lors = staged.scattered_lors;
  out.random_lors = staged.random_lors;
  out.slice_start = staged.slice_start;
#if defined(__SSE2__)
  _mm_sfence();  // the streamed lines are visible before the slot is handed over
#endif
}

std::unique_ptr<SliceProducer> make_slice_producer(const Model& model,
                                                   const std::vector<Motor>& motors,
                                                   std::uint64_t seed, unsigned threads,
                                                   std::uint64_t end_slice) {
  // The caller generates too (simulator.cpp): threads - 1 workers. A few slices a thread
  // ahead: enough to ride out scheduling jitter, few enough that a count limit wastes
  // little work (the slices made beyond it).
  const std::size_t workers = std::max(1u, threads - 1);
  return std::make_unique<SliceProducer>(
      workers, 4 * (workers + 1), end_slice, [&model, motors, seed]() -> SliceProducer::Generate {
        auto gen = std::make_shared<Generator>(model, motors);
        auto staged = std::make_shared<SliceRows>();
        return [gen, staged, &model, seed](std::uint64_t s, SliceRows& out) {
          generate_slice(*gen, model, seed, s, *staged);
          publish_slice(*staged, out);
        };
      });
}

}  // namespace peptflow::sim::detail
