// A stand-in service for the launcher tests: reports readiness and watchdog pings through the
// sd_notify client like a real service, and misbehaves on request.
//
//   --pid-file F        append this process's pid to F
//   --out TEXT          print TEXT as a line on stdout (repeatable); --err TEXT: on stderr
//   --partial TEXT      print TEXT on stdout without a newline
//   --print-env NAME    print "NAME=<value>" on stdout
//   --status TEXT       send STATUS=TEXT after READY=1
//   --no-ready          never send READY=1
//   --crash             raise SIGSEGV right after READY=1
//   --crash-times N --state F   crash only while the start count kept in F is at most N
//   --exit CODE         exit with CODE right after READY=1
//   --delay-ms N        with --crash or --exit: wait N ms after READY=1 first
//   --watchdog-pings N  send only N watchdog pings, then hang (default: ping forever)
//   --watchdog-trigger  send WATCHDOG=trigger right after READY=1
//   --ignore-term       ignore SIGTERM
//   --grandchild F      fork a child that waits forever; append its pid to F
//   --config F          accepted and ignored (stands in for a service binary in unit tests)
//
// Otherwise it runs until SIGTERM or SIGINT, then sends STOPPING=1 and exits 0.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include <sys/resource.h>

#include "apo/common/sd_notify.hpp"

namespace {

void append_line(const std::string& path, const std::string& line) {
  std::ofstream out(path, std::ios::app);
  out << line << '\n';
}

// Increments the start counter kept in `path` and returns the new count.
int count_start(const std::string& path) {
  int count = 0;
  {
    std::ifstream in(path);
    in >> count;
  }
  ++count;
  std::ofstream(path, std::ios::trunc) << count << '\n';
  return count;
}

}  // namespace

int main(int argc, char** argv) {
  // Crashes on purpose: never leave a core file behind.
  const rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);

  bool ready = true;
  bool crash = false;
  bool ignore_term = false;
  int crash_times = -1;
  int exit_code = -1;
  long watchdog_pings = -1;
  bool watchdog_trigger = false;
  long delay_ms = 0;
  std::string state_file;
  std::string status;
  std::string grandchild_file;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "missing value after %s\n", argv[i]);
        std::exit(64);
      }
      return argv[++i];
    };
    if (arg == "--pid-file") {
      append_line(value(), std::to_string(getpid()));
    } else if (arg == "--out") {
      std::printf("%s\n", value().c_str());
    } else if (arg == "--err") {
      std::fprintf(stderr, "%s\n", value().c_str());
    } else if (arg == "--partial") {
      std::printf("%s", value().c_str());
    } else if (arg == "--print-env") {
      const std::string name = value();
      const char* v = std::getenv(name.c_str());
      std::printf("%s=%s\n", name.c_str(), v == nullptr ? "<unset>" : v);
    } else if (arg == "--status") {
      status = value();
    } else if (arg == "--no-ready") {
      ready = false;
    } else if (arg == "--crash") {
      crash = true;
    } else if (arg == "--crash-times") {
      crash_times = std::atoi(value().c_str());
    } else if (arg == "--state") {
      state_file = value();
    } else if (arg == "--exit") {
      exit_code = std::atoi(value().c_str());
    } else if (arg == "--delay-ms") {
      delay_ms = std::atol(value().c_str());
    } else if (arg == "--watchdog-pings") {
      watchdog_pings = std::atol(value().c_str());
    } else if (arg == "--watchdog-trigger") {
      watchdog_trigger = true;
    } else if (arg == "--ignore-term") {
      ignore_term = true;
    } else if (arg == "--grandchild") {
      grandchild_file = value();
    } else if (arg == "--config") {
      value();
    } else {
      std::fprintf(stderr, "unknown argument %s\n", argv[i]);
      return 64;
    }
  }
  std::fflush(stdout);
  std::fflush(stderr);

  if (!grandchild_file.empty()) {
    const pid_t child = fork();
    if (child == 0) {
      while (true) {
        pause();  // default dispositions: SIGTERM ends it
      }
    }
    append_line(grandchild_file, std::to_string(child));
  }

  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  if (ignore_term) {
    signal(SIGTERM, SIG_IGN);
  } else {
    sigaddset(&set, SIGTERM);
  }
  sigprocmask(SIG_BLOCK, &set, nullptr);

  if (crash_times >= 0 && !state_file.empty()) {
    crash = count_start(state_file) <= crash_times;
  }
  if (ready) {
    apo::notify_ready();
  }
  if (!status.empty()) {
    apo::notify_status(status);
  }
  if (watchdog_trigger) {
    apo::sd_notify_send("WATCHDOG=trigger");
  }
  if ((crash || exit_code >= 0) && delay_ms > 0) {
    const timespec delay{static_cast<time_t>(delay_ms / 1000), (delay_ms % 1000) * 1'000'000};
    nanosleep(&delay, nullptr);
  }
  if (crash) {
    signal(SIGSEGV, SIG_DFL);
    raise(SIGSEGV);
  }
  if (exit_code >= 0) {
    return exit_code;
  }

  const auto watchdog = apo::watchdog_interval();
  timespec timeout{1, 0};
  if (watchdog) {
    const auto half = *watchdog / 2;
    timeout.tv_sec = static_cast<time_t>(half.count() / 1'000'000);
    timeout.tv_nsec = static_cast<long>(half.count() % 1'000'000) * 1000;
  }
  while (true) {
    if (watchdog && watchdog_pings != 0) {
      apo::notify_watchdog();
      if (watchdog_pings > 0) {
        --watchdog_pings;
      }
    }
    const int signal = sigtimedwait(&set, nullptr, &timeout);
    if (signal == SIGTERM || signal == SIGINT) {
      apo::notify_stopping();
      return 0;
    }
  }
}
