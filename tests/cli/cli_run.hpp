// tests/robustness/cli_run.hpp - start the peptflow binary as a child process, to kill,
// interrupt or wait for it.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

namespace peptflow::test {

/// A running `peptflow ARGS...` whose stdout goes to /dev/null and stderr to `err_path`.
class Child {
 public:
  Child(const std::vector<std::string>& args, const std::filesystem::path& err_path) {
    std::vector<std::string> argv_s{PEPTFLOW_CLI};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    pid_ = ::fork();
    if (pid_ == 0) {
      const int out = ::open("/dev/null", O_WRONLY);
      const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (out >= 0) ::dup2(out, 1);
      if (err >= 0) ::dup2(err, 2);
      std::vector<char*> argv;
      for (auto& a : argv_s) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      wait();
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const noexcept { return pid_; }
  void signal(int signo) const { ::kill(pid_, signo); }
  /// Waits for the end; returns the exit code, or 128 + signal if it was killed.
  int wait() {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    reaped_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
};

/// Runs `peptflow ARGS...` to the end; returns the exit code and the seconds it took.
inline std::pair<int, double> run_to_end(const std::vector<std::string>& args,
                                         const std::filesystem::path& err_path) {
  const auto t0 = std::chrono::steady_clock::now();
  Child c(args, err_path);
  const int code = c.wait();
  return {code, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
}

}  // namespace peptflow::test
