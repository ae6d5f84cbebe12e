// apps/peptflow/progress.hpp - progress of long runs on stderr, only when it is a terminal.
#pragma once

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace peptflow::cli {

/// Prints "\r<what>: N rows (R M/s)" to stderr at most twice a second while rows are
/// counted, and clears the line at the end. Silent when stderr is not a terminal (CI,
/// pipes, log files), so outputs stay clean.
class Progress {
 public:
  explicit Progress(std::string what) : what_(std::move(what)), enabled_(::isatty(2) == 1) {}
  ~Progress() { finish(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void add(std::uint64_t rows) {
    rows_ += rows;
    if (!enabled_) return;
    const auto now = Clock::now();
    if (now - last_ < std::chrono::milliseconds(500)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - start_).count();
    fmt::print(stderr, "\r{}: {:.3f} M rows ({:.2f} M/s)   ", what_,
               static_cast<double>(rows_) / 1e6,
               s > 0 ? static_cast<double>(rows_) / s / 1e6 : 0.0);
    std::fflush(stderr);
    shown_ = true;
  }

  void finish() {
    if (shown_) fmt::print(stderr, "\r{:<60}\r", "");
    shown_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::string what_;
  bool enabled_;
  bool shown_ = false;
  std::uint64_t rows_ = 0;
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_ = start_;
};

}  // namespace peptflow::cli
