#pragma once

#include <string>

#include "apo/launch/launch_file.hpp"

namespace apo::launch {

/// The program `spec.command[0]` names: the path itself if it contains a '/', else the first
/// executable of that name in the PATH of the service's environment. Throws LaunchFileError
/// naming the file and key when there is none.
std::string resolve_executable(const LaunchFile& file, const ServiceSpec& spec);

/// Runs every service of `file` as a child process and supervises it: output relayed line by
/// line as "[name] ...", readiness and watchdog over a per-child $NOTIFY_SOCKET, restarts with
/// exponential back-off. Returns when all services have ended, or after SIGINT/SIGTERM/SIGHUP
/// has stopped them all (stop signal, then SIGKILL after the stop timeout). Returns 0, or 1 if
/// any service failed permanently. Throws LaunchFileError when a program cannot be found (before
/// anything is started), std::system_error when the supervisor itself cannot be set up.
///
/// It blocks SIGINT, SIGTERM, SIGHUP and SIGCHLD in the calling thread, ignores SIGPIPE and makes
/// the process a child subreaper: call it from a single-threaded process's main thread.
int supervise(const LaunchFile& file);

}  // namespace apo::launch
