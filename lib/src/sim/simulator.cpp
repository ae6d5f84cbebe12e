// The simulator: options, the time slices and the hand-out of their rows, on the calling
// thread (threads = 1) or from worker threads (producer.hpp). The candidates are made by
// generator.cpp (two faces) and ring.cpp (ring).
#include "peptflow/sim/simulator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "generator.hpp"
#include "peptflow/core/error.hpp"
#include "producer.hpp"

namespace peptflow::sim {

namespace {

/// Candidate emissions per time slice (on average). Fixes the slice length from the
/// options; any value gives a valid stream, this one keeps reseeding costs negligible.
constexpr double kCandidatesPerSlice = 4096.0;
/// Without a time limit, this many emissions in a row without a LoR is an error.
constexpr std::uint64_t kMaxMissesInARow = 100'000'000;

}  // namespace

void SimulationOptions::validate() const {
  camera.validate();
  if (duration_ms && (!std::isfinite(*duration_ms) || !(*duration_ms > 0.0)))
    throw OptionError("duration_ms", fmt::format("must be > 0, not {}", *duration_ms));
  if (max_lors && *max_lors == 0) throw OptionError("max_lors", "must be at least 1");
  if (threads == 0) throw OptionError("threads", "must be at least 1");
  // Each thread holds its own slices of LoRs: 100,000 threads exhaust memory and never start.
  if (threads > 4096)
    throw OptionError("threads", fmt::format("must be at most 4096, got {}", threads));
}

struct Simulator::Impl {
  Scene scene;
  SimulationOptions options;
  SimulationSummary summary;
  detail::Model model;
  std::vector<detail::Motor> motors;
  std::unique_ptr<detail::Generator> gen;  // streaming (single-thread) state
  std::uint64_t slice = 0;
  double slice_end = 0;
  double t = 0;
  std::uint64_t misses_in_a_row = 0;
  bool done = false;
  // Threaded mode: the workers (started at the first call), the slice being handed out
  // and the next row of it; the slice the caller made itself (`own`, slice own_index,
  // while own_full), on lines of its own (the workers write theirs at the same time).
  std::unique_ptr<detail::SliceProducer> producer;
  std::uint64_t current = 0;
  std::size_t current_row = 0;
  alignas(128) detail::SliceRows own;
  std::uint64_t own_index = 0;
  bool own_full = false;

  void start_slice(std::uint64_t s) {
    slice = s;
    gen->begin_slice(options.seed, s);
    t = static_cast<double>(s) * model.slice_ms;
    slice_end = static_cast<double>(s + 1) * model.slice_ms;
  }

  void count(double origin) {
    if (origin > 0.0)
      ++summary.true_lors;
    else if (origin < 0.0)
      ++summary.scattered_lors;
    else
      ++summary.random_lors;
  }

  /// The first slice the time limit excludes (all slices without one).
  std::uint64_t end_slice() const {
    if (!options.duration_ms) return UINT64_MAX;
    const double end = *options.duration_ms;
    auto n = static_cast<std::uint64_t>(std::max(0.0, std::ceil(end / model.slice_ms)));
    while (n > 0 && static_cast<double>(n - 1) * model.slice_ms >= end) --n;
    while (static_cast<double>(n) * model.slice_ms < end) ++n;
    return n;
  }

  /// The candidates of slice `s` that followed its last handed-out row without a LoR.
  void add_misses(std::uint64_t candidates, bool timed) {
    summary.candidates += candidates;
    if (!timed && (misses_in_a_row += candidates) >= kMaxMissesInARow) throw_no_lor();
  }

  /// Hands out up to `want` rows of the current slice `s` from its row `current_row`,
  /// before the time limit `end` (if `timed`); sets `done` at the limit.
  std::size_t take_rows(const detail::SliceRows& s, std::size_t want, bool timed, double end,
                        LorBatch& out) {
    const std::size_t rows = s.origin.size();
    std::size_t take = std::min(want, rows - current_row);
    if (timed && s.core[(current_row + take - 1) * 7] >= end) {
      std::size_t k = 0;
      while (k < take && s.core[(current_row + k) * 7] < end) ++k;
      take = k;
      done = true;
    }
    if (take == 0) return 0;
    misses_in_a_row = 0;
    const auto first = static_cast<std::ptrdiff_t>(current_row);
    const auto last = static_cast<std::ptrdiff_t>(current_row + take);
    std::vector<double>& core = out.storage();
    std::vector<double>& origin = out.extras()[0].values;
    core.insert(core.end(), s.core.begin() + first * 7, s.core.begin() + last * 7);
    origin.insert(origin.end(), s.origin.begin() + first, s.origin.begin() + last);
    if (current_row == 0 && take == rows) {  // the whole slice: its counts are known
      summary.true_lors += s.true_lors;
      summary.scattered_lors += s.scattered_lors;
      summary.random_lors += s.random_lors;
    } else {
      for (std::size_t r = current_row; r < current_row + take; ++r) count(s.origin[r]);
    }
    summary.candidates +=
        s.tried[current_row + take - 1] - (current_row ? s.tried[current_row - 1] : 0);
    summary.time_ms = s.core[(current_row + take - 1) * 7];
    current_row += take;
    return take;
  }

  /// Slice `current`, made by the caller or by a worker. The caller makes it itself when no
  /// worker has claimed it; while a worker is still making it, the caller makes the next
  /// unclaimed slice (so the caller is one of the `threads` generating, and the rows it
  /// makes stay in its own cache).
  const detail::SliceRows& current_slice() {
    if (own_full && own_index == current) return own;
    if (!own_full) {
      std::uint64_t j = 0;
      if (producer->claim_next(current + 1, j) ||
          (!producer->made(current) && producer->claim_next(UINT64_MAX, j))) {
        detail::generate_slice(*gen, model, options.seed, j, own);
        own_index = j;
        own_full = true;
        if (j == current) return own;
      }
    }
    return producer->acquire(current);
  }

  bool next_threaded(LorBatch& out, std::size_t want) {
    const bool timed = options.duration_ms.has_value();
    const double end = timed ? *options.duration_ms : 0.0;
    const std::uint64_t last = end_slice();
    if (!producer)
      producer = detail::make_slice_producer(model, motors, options.seed, options.threads, last);
    std::size_t made = 0;
    while (made < want) {
      if (current >= last) {
        done = true;
        break;
      }
      const detail::SliceRows& s = current_slice();
      const std::size_t rows = s.origin.size();
      if (current_row < rows) {
        made += take_rows(s, want - made, timed, end, out);
        if (done) break;
      }
      if (current_row == rows) {
        // The slice's trailing candidates that gave no LoR.
        add_misses(s.candidates - (rows ? s.tried[rows - 1] : 0), timed);
        summary.time_ms = s.slice_start + model.slice_ms;
        producer->release(current);
        if (own_full && own_index == current) own_full = false;
        ++current;
        current_row = 0;
      }
    }
    if (timed && done) summary.time_ms = end;
    return made > 0;
  }

  [[noreturn]] void throw_no_lor() const {
    throw Error(
        fmt::format("simulate: {} emissions in a row gave no LoR before t = {} ms: the "
                    "tracers are outside the field of view and there are no randoms",
                    misses_in_a_row, summary.time_ms));
  }

  bool next_streaming(LorBatch& out, std::size_t want) {
    std::vector<double>& core = out.storage();
    std::vector<double>& origin = out.extras()[0].values;
    const double inv_rate = 1.0 / model.candidate_rate;
    const bool timed = options.duration_ms.has_value();
    const double end = timed ? *options.duration_ms : 0.0;
    detail::Row row;
    std::size_t made = 0;
    while (made < want) {
      t += gen->rng.exponential() * inv_rate;
      if (t >= slice_end) {
        start_slice(slice + 1);
        continue;
      }
      if (timed && t >= end) {
        done = true;
        break;
      }
      ++summary.candidates;
      if (!gen->candidate(t, row)) {
        if (!timed && ++misses_in_a_row >= kMaxMissesInARow) {
          summary.time_ms = t;
          throw_no_lor();
        }
        continue;
      }
      misses_in_a_row = 0;
      core.insert(core.end(), row.v, row.v + 7);
      origin.push_back(row.origin);
      count(row.origin);
      ++made;
    }
    summary.time_ms = timed && done ? end : t;
    return made > 0;
  }
};

Simulator::Simulator(Scene scene, SimulationOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.scene = std::move(scene);
  s.options = std::move(options);
  s.options.validate();
  s.scene.validate(s.options.camera);
  s.model = detail::make_model(s.options.camera, s.scene, kCandidatesPerSlice);
  s.motors = detail::make_motors(s.scene);
  s.gen = std::make_unique<detail::Generator>(s.model, s.motors);
  s.start_slice(0);
}

Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

const SimulationSummary& Simulator::summary() const noexcept { return impl_->summary; }
const Scene& Simulator::scene() const noexcept { return impl_->scene; }
const SimulationOptions& Simulator::options() const noexcept { return impl_->options; }
double Simulator::emission_rate_per_ms() const noexcept { return impl_->model.emission_rate; }
double Simulator::random_rate_per_ms() const noexcept { return impl_->model.random_rate; }

double Simulator::expected_rate_per_ms(const std::vector<Eigen::Vector3d>& positions) const {
  const Impl& s = *impl_;
  if (positions.size() != s.scene.tracers.size())
    throw OptionError("positions", fmt::format("need one position per tracer ({}), got {}",
                                               s.scene.tracers.size(), positions.size()));
  if (s.model.constant_rate) return s.model.candidate_rate;
  double rate = s.model.random_rate, previous = 0.0;
  for (std::size_t k = 0; k < positions.size(); ++k) {
    const double share = s.model.cumulative_activity[k] - previous;
    previous = s.model.cumulative_activity[k];
    rate += s.model.emission_rate * share * s.options.camera.acceptance(positions[k]);
  }
  return rate;
}

bool Simulator::next(LorBatch& out, std::size_t max_rows) {
  if (max_rows == 0) throw OptionError("max_rows", "must be at least 1");
  Impl& s = *impl_;
  out.clear();
  if (out.extras().size() != 1 || out.extras()[0].name != kOriginColumn) {
    out.extras().clear();
    out.add_extra(kOriginColumn);
  }
  std::size_t want = max_rows;
  if (s.options.max_lors) {
    const std::uint64_t left = *s.options.max_lors - s.summary.lors();
    if (left < want) want = static_cast<std::size_t>(left);
  }
  if (s.done || want == 0) {
    s.done = true;
    return false;
  }
  out.reserve(std::min<std::size_t>(want, 1 << 16));
  const bool any = s.options.threads > 1 ? s.next_threaded(out, want) : s.next_streaming(out, want);
  if (s.options.max_lors && s.summary.lors() >= *s.options.max_lors) s.done = true;
  return any;
}

}  // namespace peptflow::sim
