#include "peptflow/core/atomic_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <system_error>

#include "peptflow/core/error.hpp"

namespace peptflow {

namespace fs = std::filesystem;

namespace {

/// Removes the temporaries ".NAME.tmp-PID-N" of `target` left by processes that no longer
/// exist (killed before they could commit or clean up). A live process's temporary is left
/// alone: it may be another run writing the same output. Best effort: errors are ignored.
void remove_stale_temporaries(const fs::path& dir, const fs::path& target) {
  std::string prefix(1, '.');  // built by appends: GCC 12 warns falsely on "." + string
  prefix.append(target.filename().string()).append(".tmp-");
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = name.substr(prefix.size());  // "PID-N"
    const std::size_t dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos || dash > 9) continue;
    long pid = 0;
    bool digits = true;
    for (std::size_t k = 0; k < dash; ++k) {
      if (rest[k] < '0' || rest[k] > '9')
        digits = false;
      else
        pid = pid * 10 + (rest[k] - '0');
    }
    if (!digits || pid <= 0 || pid == static_cast<long>(::getpid())) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == -1 && errno == ESRCH) {
      std::error_code rm;
      fs::remove(it->path(), rm);
    }
  }
}

/// `target` with its symlinks followed (at most 40 levels, as the kernel allows), or
/// `target` itself when it is not a link. Throws IoError for a dangling or looping link.
fs::path follow_symlinks(const fs::path& target) {
  fs::path p = target;
  std::error_code ec;
  for (int depth = 0; fs::is_symlink(fs::symlink_status(p, ec)); ++depth) {
    if (depth == 40) throw IoError("write", target.string(), "too many levels of symbolic links");
    fs::path next = fs::read_symlink(p, ec);
    if (ec) throw IoError("write", target.string(), ec.message());
    p = next.is_absolute() ? next : p.parent_path() / next;
  }
  return p;
}

/// Throws IoError unless `path` (symlinks followed) is absent or a writable regular file.
void check_replaceable(const fs::path& shown, const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    throw IoError("write", shown.string(), std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) throw IoError("write", shown.string(), "it is a directory");
  if (!S_ISREG(st.st_mode))
    throw IoError("write", shown.string(),
                  "it is not a regular file (a device, FIFO or socket): an output only "
                  "replaces regular files");
  // Mode bits, not access(): root may write anything, but a file made read-only is
  // protected on purpose.
  if ((st.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0 || ::access(path.c_str(), W_OK) != 0)
    throw IoError("write", shown.string(),
                  "it is read-only: refusing to replace it (make it writable or remove it)");
}

}  // namespace

fs::path check_output_path(const fs::path& target) {
  const fs::path resolved = follow_symlinks(target);
  std::error_code ec;
  if (resolved != target && !fs::exists(resolved, ec))
    throw IoError("write", target.string(),
                  fmt::format("it is a symlink to {}, which does not exist (a dangling link "
                              "is not followed: remove it or point it at a file)",
                              resolved.string()));
  const fs::path dir = resolved.has_parent_path() ? resolved.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec))
    throw IoError("write", target.string(),
                  fmt::format("directory {} does not exist", dir.string()));
  check_replaceable(target, resolved);
  return resolved;
}

AtomicOutput::AtomicOutput(fs::path target)
    : target_(std::move(target)), resolved_(check_output_path(target_)) {
  static std::atomic<unsigned> counter{0};
  const fs::path dir = resolved_.has_parent_path() ? resolved_.parent_path() : fs::path(".");
  remove_stale_temporaries(dir, resolved_);
  temp_ = dir / fmt::format(".{}.tmp-{}-{}", resolved_.filename().string(), ::getpid(),
                            counter.fetch_add(1));
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);  // best effort: a destructor never throws
  }
}

void AtomicOutput::start_writeback() const noexcept {
#if defined(__linux__) && defined(SYNC_FILE_RANGE_WRITE)
  // Any descriptor of the file reaches its page cache; a read-only one suffices.
  const int fd = ::open(temp_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE);
  ::close(fd);
#endif
}

void AtomicOutput::commit() {
  // fsync the data before the rename so that a crash cannot leave a renamed but empty file.
  int fd = ::open(temp_.c_str(), O_RDONLY);
  if (fd < 0) throw IoError("commit", target_.string(), std::strerror(errno));
  // A write the kernel could not complete (a full disk under delayed allocation, EIO)
  // surfaces here: the target is left as it was. Filesystems without fsync (EINVAL) and
  // read-only ones (EROFS, where the rename fails anyway) are not that.
  if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) {
    const int error = errno;
    ::close(fd);
    throw IoError("write", target_.string(),
                  fmt::format("the data could not be flushed to disk: {}", std::strerror(error)));
  }
  ::close(fd);
  if (std::rename(temp_.c_str(), resolved_.c_str()) != 0)
    throw IoError("rename onto", target_.string(), std::strerror(errno));
  committed_ = true;
}

void refuse_overwriting_input(const fs::path& output, const std::vector<fs::path>& inputs) {
  for (const fs::path& in : inputs) {
    std::error_code ec;
    if (fs::equivalent(output, in, ec) && !ec)
      throw IoError("write", output.string(),
                    in == output ? "it is also an input of this run: an output never replaces "
                                   "an input (choose another output name)"
                                 : fmt::format("it is the same file as the input {}: an output "
                                               "never replaces an input (choose another name)",
                                               in.string()));
  }
}

namespace {
void write_temporary(const AtomicOutput& out, const std::string& text) {
  std::FILE* f = std::fopen(out.temp_path().c_str(), "wb");
  if (!f) throw IoError("create", out.temp_path().string(), std::strerror(errno));
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok)
    throw IoError("write", out.temp_path().string(), std::strerror(errno));
}
}  // namespace

void write_file_atomic(const fs::path& path, const std::string& text) {
  AtomicOutput out(path);
  write_temporary(out, text);
  out.commit();
}

void write_files_atomic(const std::vector<std::pair<fs::path, std::string>>& files) {
  std::vector<std::unique_ptr<AtomicOutput>> outs;
  for (const auto& [path, text] : files) {
    outs.push_back(std::make_unique<AtomicOutput>(path));
    write_temporary(*outs.back(), text);
  }
  for (auto& o : outs) o->commit();
}

}  // namespace peptflow
