#pragma once

// The pipeline's processes for `apo demo`: the services of a launch file, run by `apo launch`'s
// supervisor (apo::launch::supervise) in a child process of the demo. The demo learns from the
// supervisor's messages (services/cli/launch/README.md, "Output") when each service is up and
// when one ends, keeps every line in a log file and the last lines of each service for error
// reports, and stops the supervisor (and with it every service) by its pid.

#include <chrono>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

#include "apo/launch/launch_file.hpp"

namespace apo::cli {

/// Something the supervisor reported about one service, or about itself.
struct PipelineEvent {
  enum class Kind {
    kStarted,  ///< the service's process was started (pid set)
    kReady,    ///< it reported READY=1 (type simple: it was started)
    kEnded,    ///< it exited, was killed, timed out or could not start: `line` says which
    kGone,     ///< the supervisor itself exited: `line` says how
  };
  Kind kind;
  std::string service;  ///< empty for kGone
  pid_t pid = 0;
  std::string line;  ///< the supervisor's message, without "[launch] "
};

class PipelineProcesses {
 public:
  /// Forks the supervisor of `file` (every line it and the services write goes to `log_file`).
  /// Call while the process is still single-threaded (before any DDS participant): the child
  /// runs the supervisor without exec. The child gets SIGTERM if this process dies and has its
  /// own process group, so a terminal's Ctrl-C reaches the demo only, and the demo stops it once.
  /// @throws std::system_error if the pipes or the fork fail, std::runtime_error if the log
  /// file cannot be written.
  PipelineProcesses(const launch::LaunchFile& file, const std::filesystem::path& log_file);
  /// Stops the supervisor if it still runs (see stop()).
  ~PipelineProcesses();
  PipelineProcesses(const PipelineProcesses&) = delete;
  PipelineProcesses& operator=(const PipelineProcesses&) = delete;
  PipelineProcesses(PipelineProcesses&&) = delete;
  PipelineProcesses& operator=(PipelineProcesses&&) = delete;

  /// Reads what the supervisor and the services wrote since the last call (never blocks) and
  /// returns the supervisor's events in order. After stop() began, ends are not events.
  std::vector<PipelineEvent> poll();

  /// SIGTERM to the supervisor, which stops every service (stop signal, then SIGKILL after the
  /// service's stop timeout); keeps reading output until it exits; SIGKILL after `timeout`.
  /// Returns the supervisor's exit status (128 + signal if killed). Idempotent.
  int stop(std::chrono::milliseconds timeout);

  /// Also copy every line to this process's stderr as it comes (`apo demo --verbose`).
  void set_echo(bool echo) { echo_ = echo; }

  pid_t supervisor_pid() const { return pid_; }
  /// The pid of each service's (latest) process, once started.
  const std::map<std::string, pid_t>& service_pids() const { return service_pids_; }
  bool all_ready() const;
  /// The last lines a service wrote (stdout and stderr, with the "[name] " prefix removed).
  std::vector<std::string> recent_output(const std::string& service) const;
  const std::filesystem::path& log_file() const { return log_path_; }

 private:
  void read_pipe(int& fd, std::string& buffer, bool is_stderr, std::vector<PipelineEvent>& out);
  void on_line(const std::string& line, bool is_stderr, std::vector<PipelineEvent>& out);
  void on_supervisor_message(const std::string& text, std::vector<PipelineEvent>& out);
  void check_exit(std::vector<PipelineEvent>& out);

  std::vector<std::string> names_;  // longest first, so "a-b" is matched before "a"
  std::map<std::string, bool> simple_;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  std::string out_buffer_;
  std::string err_buffer_;
  std::optional<int> exit_status_;
  bool stopping_ = false;
  bool echo_ = false;
  std::filesystem::path log_path_;
  std::ofstream log_;
  std::map<std::string, pid_t> service_pids_;
  std::map<std::string, bool> ready_;
  std::map<std::string, std::deque<std::string>> recent_;
};

}  // namespace apo::cli
