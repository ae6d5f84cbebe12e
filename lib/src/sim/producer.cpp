// The simulator's threaded mode: slices generated ahead of the consumer (producer.hpp).
#include "producer.hpp"

#include <algorithm>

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
        return [gen, &model, seed](std::uint64_t s, SliceRows& out) {
          generate_slice(*gen, model, seed, s, out);
        };
      });
}

}  // namespace peptflow::sim::detail
