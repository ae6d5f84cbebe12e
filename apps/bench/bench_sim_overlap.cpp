// peptflow_bench_sim_overlap: what two simulator workers cost each other when they really
// run at the same time, measured even on a loaded machine.
//
// Two threads generate time slices of the bench_sim faces (or ring) scene, slice by slice
// (sim/producer.hpp generate_slice). For each slice a thread books its own CPU time under
// "together" when the other thread's CPU clock (pthread_getcpuclockid) advanced by at least
// 95 % of the slice's wall time, under "alone" when by at most 5 %, and drops the slice when
// it was itself preempted (own CPU below 95 % of wall) or the overlap was partial. So the
// load of the machine decides only how many slices land in each column, not their cost.
// Three layouts of the two slots being filled:
//   neighbours  two SliceRows side by side, the first at the start of a line (the layout
//               of OrderedProducer's slots before the fix: 112-byte slots, so a line
//               holds the end of one slot and the start of the next, and every row written
//               updates a vector end pointer or a counter);
//   padded      two slots 128-byte aligned (what OrderedProducer now does);
//   producer    the simulator's real OrderedProducer (window 8, slots handed out in order
//               to a consumer that only releases them), each slice timed by its worker.
// A "together / alone" ratio above 1 is CPU the workers lose to each other.
//
//   peptflow_bench_sim_overlap [--slices 6000] [--camera faces|ring]
#include <fmt/format.h>
#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "peptflow/sim/simulator.hpp"
#include "producer.hpp"

namespace {

using namespace peptflow;
using namespace peptflow::sim::detail;

double seconds(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct alignas(128) Booked {
  double together = 0, alone = 0;
  long n_together = 0, n_alone = 0, dropped = 0;
};

/// Two slots side by side from the start of a line, as two neighbours of the
/// std::vector<SliceRows> of OrderedProducer before it padded them: slot 1 starts in the
/// line that holds the end of slot 0 (its counters).
struct alignas(64) Neighbours {
  SliceRows rows[2];
};
static_assert(sizeof(SliceRows) % 64 != 0, "the neighbours must share a line");

struct alignas(128) PaddedRows {
  SliceRows rows;
};

/// Books one slice of the calling thread, `other` being the other worker's CPU clock.
template <class F>
void timed(clockid_t other, Booked& b, F&& make) {
  const double w0 = seconds(CLOCK_MONOTONIC), m0 = seconds(CLOCK_THREAD_CPUTIME_ID);
  const double o0 = seconds(other);
  make();
  const double dw = seconds(CLOCK_MONOTONIC) - w0, dm = seconds(CLOCK_THREAD_CPUTIME_ID) - m0;
  const double dother = seconds(other) - o0;
  if (dm < 0.95 * dw) {
    ++b.dropped;
  } else if (dother >= 0.95 * dw) {
    b.together += dm;
    ++b.n_together;
  } else if (dother <= 0.05 * dw) {
    b.alone += dm;
    ++b.n_alone;
  } else {
    ++b.dropped;
  }
}

struct Setup {
  Model model;
  std::vector<Motor> motors;
};

void print(const char* layout, const Booked* b) {
  Booked s;
  for (int w = 0; w < 2; ++w) {
    s.together += b[w].together;
    s.alone += b[w].alone;
    s.n_together += b[w].n_together;
    s.n_alone += b[w].n_alone;
    s.dropped += b[w].dropped;
  }
  const double t = s.n_together ? 1e6 * s.together / static_cast<double>(s.n_together) : 0;
  const double a = s.n_alone ? 1e6 * s.alone / static_cast<double>(s.n_alone) : 0;
  fmt::print("| {} | {} | {:.1f} | {} | {:.1f} | {} | {:.2f} |\n", layout, s.n_together, t,
             s.n_alone, a, s.dropped, a > 0 ? t / a : 0.0);
}

/// Two threads fill `slot(w)` with slices w, w + 2, w + 4, ... below `slices`.
template <class SlotOf>
void two_threads(const Setup& st, std::uint64_t slices, SlotOf slot, Booked* b) {
  pthread_t ids[2];
  std::atomic<int> started{0};
  auto work = [&](int w) {
    ids[w] = pthread_self();
    ++started;
    while (started.load() < 2) {
    }
    clockid_t other;
    pthread_getcpuclockid(ids[1 - w], &other);
    Generator g(st.model, st.motors);
    for (std::uint64_t s = static_cast<std::uint64_t>(w); s < slices; s += 2)
      timed(other, b[w], [&] { generate_slice(g, st.model, 1, s, slot(w)); });
  };
  std::thread t0(work, 0), t1(work, 1);
  t0.join();
  t1.join();
}

void producer_run(const Setup& st, std::uint64_t slices, Booked* b) {
  std::atomic<int> started{0}, known{0};
  pthread_t ids[2];
  {
    SliceProducer producer(2, 8, slices, [&]() -> SliceProducer::Generate {
      const int w = started++;
      ids[w] = pthread_self();
      ++known;
      while (known.load() < 2) {
      }
      auto g = std::make_shared<Generator>(st.model, st.motors);
      clockid_t other;
      pthread_getcpuclockid(ids[1 - w], &other);
      return [g, other, w, &st, b](std::uint64_t s, SliceRows& out) {
        timed(other, b[w], [&] { generate_slice(*g, st.model, 1, s, out); });
      };
    });
    for (std::uint64_t s = 0; s < slices; ++s) {
      producer.acquire(s);
      producer.release(s);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t slices = 6000;
  std::string camera = "faces";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--slices"))
      slices = std::stoull(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--camera"))
      camera = argv[i + 1];
  }
  sim::SimulationOptions o;
  o.camera.geometry = sim::camera_geometry_from_string(camera.c_str(), "--camera");
  sim::Scene scene;
  scene.tracers.push_back(sim::Tracer{sim::Circle{o.camera.centre()}, 1.0});
  const Setup st{make_model(o.camera, scene, 4096.0), make_motors(scene)};
  fmt::print("peptflow_bench_sim_overlap: {} camera, {} slices of 4096 candidates per layout\n\n",
             camera, slices);
  fmt::print(
      "| layout | slices together | us CPU / slice together | slices alone | us CPU / slice "
      "alone | dropped | together / alone |\n|---|---:|---:|---:|---:|---:|---:|\n");
  Booked b[2];
  auto neighbours = std::make_unique<Neighbours>();
  two_threads(
      st, slices, [&](int w) -> SliceRows& { return neighbours->rows[w]; }, b);
  print("neighbours", b);
  Booked p[2];
  std::vector<PaddedRows> padded(2);
  two_threads(
      st, slices, [&](int w) -> SliceRows& { return padded[w].rows; }, p);
  print("padded", p);
  Booked q[2];
  producer_run(st, slices, q);
  print("producer", q);
  return 0;
}
