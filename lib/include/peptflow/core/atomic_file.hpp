// peptflow/core/atomic_file.hpp - outputs that appear whole or not at all.
//
// Every output file is first written under a temporary name in the same directory
// (".NAME.tmp-PID-N") and renamed onto NAME only by commit(), so a reader never sees a
// half-written file and a failed or interrupted run leaves the previous output intact.
// If the object is destroyed without commit(), the temporary file is removed. A process
// killed outright (SIGKILL, power cut) cannot remove it: the next AtomicOutput for the same
// target removes every ".NAME.tmp-PID-N" whose process PID no longer exists, so stray
// temporaries never accumulate (docs/robustness.md, "No data lost").
//
// What an output may replace (checked when the AtomicOutput is created, before any work
// is written): a regular file that is writable. A read-only file, a directory, a device,
// a FIFO or a socket is refused. A symlink is followed: the file it points to is
// replaced and the link is kept (as a shell's `>` does); a dangling link is refused.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace peptflow {

class AtomicOutput {
 public:
  /// Reserves a temporary path beside `target` (beside the file it points to, if it is a
  /// symlink); throws IoError if the directory does not exist or the target is something
  /// an output may not replace (see above).
  explicit AtomicOutput(std::filesystem::path target);
  ~AtomicOutput();  // removes the temporary file unless committed; never throws
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  /// Where to write now.
  const std::filesystem::path& temp_path() const noexcept { return temp_; }
  /// Where the file appears on commit() (as given, not resolved).
  const std::filesystem::path& target() const noexcept { return target_; }
  /// Starts writing the temporary file's dirty pages to disk without waiting for them
  /// (Linux: sync_file_range SYNC_FILE_RANGE_WRITE; elsewhere nothing). A writer calls it
  /// after each large block so that commit()'s fsync finds most of the file on disk already
  /// and waits only for the tail. Only a hint: durability is commit()'s; errors are ignored.
  void start_writeback() const noexcept;
  /// Flushes the temporary file to disk and renames it onto the target; throws IoError.
  void commit();
  bool committed() const noexcept { return committed_; }

 private:
  std::filesystem::path target_;
  std::filesystem::path resolved_;  // target_ with symlinks followed: what rename() replaces
  std::filesystem::path temp_;
  bool committed_ = false;
};

/// The checks of AtomicOutput's constructor without reserving anything, for a command to
/// refuse a bad output before a long run: throws IoError if `target` may not be written
/// (see above); returns it with symlinks followed.
std::filesystem::path check_output_path(const std::filesystem::path& target);

/// Throws IoError if `output` is one of `inputs` (the same file: same path, a hard link or
/// a symlink to it): an output never replaces what the run reads. Inputs that do not exist
/// are ignored.
void refuse_overwriting_input(const std::filesystem::path& output,
                              const std::vector<std::filesystem::path>& inputs);

/// Writes `text` to `path` atomically (AtomicOutput: temporary file, fsync, rename).
/// Throws IoError naming the file.
void write_file_atomic(const std::filesystem::path& path, const std::string& text);

/// Writes a set of files: every temporary is complete before the first rename, so an
/// error (a bad path, a full disk) leaves none of the new set; only a kill between the
/// renames (microseconds) can leave part of it. Throws IoError naming the file.
void write_files_atomic(const std::vector<std::pair<std::filesystem::path, std::string>>& files);

}  // namespace peptflow
