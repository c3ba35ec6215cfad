#pragma once

// A child process for cross-process tests: started with fork/exec, its stdout read line by line
// with a deadline, its stderr collected. The destructor kills (SIGKILL) and reaps it if it still
// runs, so a failing test never leaves it behind. Only processes a test started are signalled.

#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

namespace apo::testing {

class Process {
 public:
  Process(std::vector<std::string> argv, std::map<std::string, std::string> env = {});
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }

  /// The next stdout line, if one arrives before the timeout (or before the process exits).
  std::optional<std::string> read_line(std::chrono::milliseconds timeout);
  /// Reads stdout lines until one satisfies pred; returns it, or nullopt at the timeout.
  std::optional<std::string> wait_for_line(const std::function<bool(const std::string&)>& pred,
                                           std::chrono::milliseconds timeout);
  /// Waits until stderr contains `text`.
  bool wait_for_stderr(const std::string& text, std::chrono::milliseconds timeout);

  void signal(int sig);
  /// Exit status (WEXITSTATUS, or 128 + signal) if the process ends within the timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  const std::string& stderr_text() const { return stderr_; }

 private:
  // Reads what is available on stdout/stderr, waiting at most `timeout`. False once both closed.
  bool pump(std::chrono::milliseconds timeout);

  pid_t pid_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  std::string out_buffer_;
  std::string stderr_;
  std::optional<int> exit_status_;
};

/// A domain id of this test process's own (parallel ctest runs never cross-talk).
int test_domain();

/// build/bin, from APO_BIN_DIR (set by ctest).
std::string bin_dir();

}  // namespace apo::testing
