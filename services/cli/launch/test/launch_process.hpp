#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <sys/types.h>

#include "temp_dir.hpp"

// Test support for running the launcher (or any program) as a real child process and watching
// its output; shared by the launcher's own tests and the systemd-unit tests in tests/systemd.

namespace apo::launch::testing {

using apo::testing::TempDir;

using namespace std::chrono_literals;

/// The apo-launch executable of this build.
std::string launcher_path();

/// A child process with stdout and stderr captured (together, in order) as lines. The
/// destructor kills it (SIGKILL) and reaps it if it is still running.
class CapturedProcess {
 public:
  /// Starts argv[0] (a path) with this process's environment plus `environment`.
  explicit CapturedProcess(
      const std::vector<std::string>& argv,
      const std::vector<std::pair<std::string, std::string>>& environment = {});
  ~CapturedProcess();
  CapturedProcess(const CapturedProcess&) = delete;
  CapturedProcess& operator=(const CapturedProcess&) = delete;
  CapturedProcess(CapturedProcess&&) = delete;
  CapturedProcess& operator=(CapturedProcess&&) = delete;

  pid_t pid() const { return pid_; }

  /// The first line at index >= `from` matching `predicate`, waiting up to `timeout` for it.
  std::optional<std::string> wait_for_line(const std::function<bool(std::string_view)>& predicate,
                                           std::chrono::milliseconds timeout, size_t from = 0);

  /// The first line containing `text`, waiting up to `timeout`.
  std::optional<std::string> wait_for(std::string_view text,
                                      std::chrono::milliseconds timeout = 10s);

  /// Waits until `count` lines contain `text`; false on timeout.
  bool wait_for_count(std::string_view text, size_t count, std::chrono::milliseconds timeout = 10s);

  /// How many lines seen so far contain `text`.
  size_t count(std::string_view text) const;

  /// Waits up to `timeout` for the process to exit and its output to end. The exit status, or
  /// 128 + the signal that killed it; nullopt on timeout.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout = 15s);

  /// Sends `signal` to the process (if it has not been reaped).
  void send_signal(int signal) const;

  const std::vector<std::string>& lines() const { return lines_; }

  /// All output so far, for failure messages.
  std::string output() const;

 private:
  // Reads what is available, waiting at most `timeout` for something to happen.
  void pump(std::chrono::milliseconds timeout);

  pid_t pid_ = -1;
  int output_fd_ = -1;
  int pid_fd_ = -1;
  std::string partial_;
  std::vector<std::string> lines_;
  std::optional<int> exit_status_;
};

/// Waits up to `timeout` until process `pid` has exited, reaping it if it is a child of this
/// process. False if it is still running.
bool wait_gone(pid_t pid, std::chrono::milliseconds timeout = 10s);

/// The pids in `file`, one per line (missing file: none).
std::vector<pid_t> read_pids(const std::filesystem::path& file);

/// The pid in a launcher line such as "[launch] x ready (pid 123)", or -1.
pid_t pid_in_line(std::string_view line);

}  // namespace apo::launch::testing
