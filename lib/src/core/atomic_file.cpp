#include "peptflow/core/atomic_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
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

}  // namespace

AtomicOutput::AtomicOutput(fs::path target) : target_(std::move(target)) {
  static std::atomic<unsigned> counter{0};
  fs::path dir = target_.parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw IoError("write", target_.string(),
                  fmt::format("directory {} does not exist", dir.string()));
  if (fs::is_directory(target_, ec)) throw IoError("write", target_.string(), "it is a directory");
  remove_stale_temporaries(dir, target_);
  temp_ = dir / fmt::format(".{}.tmp-{}-{}", target_.filename().string(), ::getpid(),
                            counter.fetch_add(1));
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);  // best effort: a destructor never throws
  }
}

void AtomicOutput::commit() {
  // fsync the data before the rename so that a crash cannot leave a renamed but empty file.
  int fd = ::open(temp_.c_str(), O_RDONLY);
  if (fd < 0) throw IoError("commit", target_.string(), std::strerror(errno));
  ::fsync(fd);
  ::close(fd);
  if (std::rename(temp_.c_str(), target_.c_str()) != 0)
    throw IoError("rename onto", target_.string(), std::strerror(errno));
  committed_ = true;
}

void write_file_atomic(const fs::path& path, const std::string& text) {
  AtomicOutput out(path);
  std::FILE* f = std::fopen(out.temp_path().c_str(), "wb");
  if (!f) throw IoError("create", out.temp_path().string(), std::strerror(errno));
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok)
    throw IoError("write", out.temp_path().string(), std::strerror(errno));
  out.commit();
}

}  // namespace peptflow
