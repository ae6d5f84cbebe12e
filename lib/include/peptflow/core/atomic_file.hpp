// peptflow/core/atomic_file.hpp - outputs that appear whole or not at all.
//
// Every output file is first written under a temporary name in the same directory
// (".NAME.tmp-PID-N") and renamed onto NAME only by commit(), so a reader never sees a
// half-written file and a failed or interrupted run leaves the previous output intact.
// If the object is destroyed without commit(), the temporary file is removed. A process
// killed outright (SIGKILL, power cut) cannot remove it: the next AtomicOutput for the same
// target removes every ".NAME.tmp-PID-N" whose process PID no longer exists, so stray
// temporaries never accumulate (docs/robustness.md, "No data lost").
#pragma once

#include <filesystem>
#include <string>

namespace peptflow {

class AtomicOutput {
 public:
  /// Reserves a temporary path beside `target`; throws IoError if the directory does not exist.
  explicit AtomicOutput(std::filesystem::path target);
  ~AtomicOutput();  // removes the temporary file unless committed; never throws
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  /// Where to write now.
  const std::filesystem::path& temp_path() const noexcept { return temp_; }
  /// Where the file appears on commit().
  const std::filesystem::path& target() const noexcept { return target_; }
  /// Flushes the temporary file to disk and renames it onto the target; throws IoError.
  void commit();
  bool committed() const noexcept { return committed_; }

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

/// Writes `text` to `path` atomically (AtomicOutput: temporary file, fsync, rename).
/// Throws IoError naming the file.
void write_file_atomic(const std::filesystem::path& path, const std::string& text);

}  // namespace peptflow
