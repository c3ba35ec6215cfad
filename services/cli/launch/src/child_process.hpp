#pragma once

#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

#include "posix.hpp"

namespace apo::launch {

// What to run in a child process.
struct SpawnRequest {
  std::string executable;                // absolute or relative path, not looked up in PATH
  std::vector<std::string> argv;         // argv[0] included
  std::vector<std::string> environment;  // "NAME=value"
  bool set_watchdog_pid = false;         // add WATCHDOG_PID=<the child's pid>
};

// A started child: its pid (also its process group id) and the read ends of its output pipes.
struct SpawnedChild {
  pid_t pid = -1;
  Fd stdout_read;
  Fd stderr_read;
};

// Forks and execs `request` with stdin on /dev/null and stdout/stderr on fresh non-blocking
// pipes, in a process group of its own (so a stop signal reaches anything it forks) and with
// PR_SET_PDEATHSIG(SIGTERM) (so it is told to stop if the launcher dies, even by SIGKILL).
// Throws std::system_error when the pipes or the fork cannot be made; a failing exec makes the
// child exit with status 127 after saying so on its stderr.
SpawnedChild spawn_child(const SpawnRequest& request);

// The path of the executable `name` refers to: `name` itself if it contains a '/', else the
// first executable file called `name` in the ':'-separated `search_path`. nullopt if none.
std::optional<std::string> find_executable(const std::string& name, const std::string& search_path);

}  // namespace apo::launch
