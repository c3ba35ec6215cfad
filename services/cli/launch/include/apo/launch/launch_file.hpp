#pragma once

#include <csignal>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

// The launch file: a JSON description of the services `apo launch` runs (README.md beside this
// library documents the format). Parsing is strict: unknown keys, wrong types, missing commands,
// duplicate names and unknown variables are errors that name the file and the key.

namespace apo::launch {

/// Environment variables by name.
using Environment = std::map<std::string, std::string>;

/// Ordered assignments (later ones may refer to earlier ones).
using Assignments = std::vector<std::pair<std::string, std::string>>;

/// When a service whose main process exited is started again (systemd's Restart=).
enum class RestartPolicy {
  kNever,      ///< never
  kOnFailure,  ///< non-zero exit, a signal other than HUP/INT/TERM/PIPE, or a watchdog/ready
               ///< timeout
  kAlways,     ///< any exit
};

/// How the launcher learns that a service is up (systemd's Type=).
enum class ServiceType {
  kNotify,  ///< the service sends READY=1 to $NOTIFY_SOCKET
  kSimple,  ///< up as soon as it is started
};

/// One service of a launch file, with every variable expanded.
struct ServiceSpec {
  std::string name;
  std::string key;                   ///< where it was defined, e.g. "services[2]", for messages
  std::vector<std::string> command;  ///< argv; command[0] is a path or a name looked up in PATH
  Assignments environment;           ///< file-level then service-level assignments
  ServiceType type = ServiceType::kNotify;
  RestartPolicy restart = RestartPolicy::kOnFailure;
  int max_restarts = 5;                    ///< consecutive restarts before giving up
  double restart_backoff_initial_s = 0.5;  ///< first restart delay; doubles per consecutive restart
  double restart_backoff_max_s = 8.0;      ///< cap of the restart delay
  double restart_reset_s = 60.0;  ///< up (ready) this long: the consecutive count starts over
  double ready_timeout_s = 10.0;  ///< type notify: READY=1 must arrive within this
  double watchdog_s = 0.0;        ///< > 0: WATCHDOG=1 must arrive within this (WATCHDOG_USEC)
  int stop_signal = SIGTERM;      ///< sent to stop the service
  double stop_timeout_s = 5.0;    ///< then SIGKILL
};

/// A parsed launch file.
struct LaunchFile {
  std::filesystem::path path;
  std::string name;              ///< "name", or the file's stem
  Environment base_environment;  ///< the environment variables were expanded from
  std::vector<ServiceSpec> services;
};

/// A malformed launch file; what() is "<file>: <key>: <what is wrong>".
class LaunchFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Expands "${NAME}" and "${NAME:-default}" (the default may itself hold variables) from
/// `environment`; "$$" is a literal '$'. Throws
/// std::invalid_argument for an unknown variable or a '$' not followed by '{' or '$'.
std::string expand_variables(std::string_view text, const Environment& environment);

/// This process's environment with the launcher's defaults: APO_BIN_DIR (the directory of the
/// running executable) and APO_SOURCE_DIR (the compiled-in source tree) unless already set. The
/// supervisor's own sd_notify variables (NOTIFY_SOCKET, WATCHDOG_USEC, WATCHDOG_PID) are removed:
/// they are not meant for the children.
Environment launch_environment();

/// Parses launch-file JSON `text`; `path` is used for messages and for the default name.
LaunchFile parse_launch_file(std::string_view text, const std::filesystem::path& path,
                             const Environment& environment);

/// Reads and parses the launch file at `path`.
LaunchFile load_launch_file(const std::filesystem::path& path, const Environment& environment);

/// The signal number for a name such as "SIGTERM" or "TERM", or 0 if unknown.
int signal_from_name(std::string_view name);

/// "SIGTERM" for 15; "signal N" for numbers without a name here.
std::string signal_name(int signal);

}  // namespace apo::launch
