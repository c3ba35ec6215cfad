#include "apo/launch/supervisor.hpp"

#include <poll.h>
#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "apo/common/sd_notify.hpp"
#include "child_process.hpp"
#include "line_splitter.hpp"
#include "notify_socket.hpp"
#include "posix.hpp"

namespace apo::launch {
namespace {

using Clock = std::chrono::steady_clock;
using TimePoint = Clock::time_point;

Clock::duration from_seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

std::string format_seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", s);
  return text;
}

// "5.0", "0.4", "12.3": the watchdog's message gives the silence with one decimal.
std::string format_tenths(double s) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", s);
  return text;
}

void log(const std::string& text) { write_all(STDERR_FILENO, "[launch] " + text + "\n"); }

// Exit by one of these counts as a clean stop, as in systemd.
bool is_clean_signal(int signal) {
  return signal == SIGHUP || signal == SIGINT || signal == SIGTERM || signal == SIGPIPE;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) {
    return "status " + std::to_string(WEXITSTATUS(status));
  }
  if (WIFSIGNALED(status)) {
    return "signal " + std::to_string(WTERMSIG(status));
  }
  return "wait status " + std::to_string(status);
}

// A private directory for the children's notify sockets, removed when the launcher ends.
class RuntimeDirectory {
 public:
  RuntimeDirectory() {
    std::string base = "/tmp";
    for (const char* name : {"XDG_RUNTIME_DIR", "TMPDIR"}) {
      const char* value = std::getenv(name);
      struct stat info {};
      if (value != nullptr && value[0] == '/' && ::stat(value, &info) == 0 &&
          S_ISDIR(info.st_mode) && ::access(value, W_OK) == 0) {
        base = value;
        break;
      }
    }
    std::string pattern = base + "/apo-launch.XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw_errno(("mkdtemp " + pattern).c_str());
    }
    path_ = pattern;
  }
  ~RuntimeDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  RuntimeDirectory(const RuntimeDirectory&) = delete;
  RuntimeDirectory& operator=(const RuntimeDirectory&) = delete;
  RuntimeDirectory(RuntimeDirectory&&) = delete;
  RuntimeDirectory& operator=(RuntimeDirectory&&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Blocks the signals the supervisor handles and reads them from a signalfd; restores on exit.
class SignalChannel {
 public:
  SignalChannel() {
    sigset_t set;
    sigemptyset(&set);
    for (const int signal : {SIGCHLD, SIGINT, SIGTERM, SIGHUP}) {
      sigaddset(&set, signal);
    }
    if (::sigprocmask(SIG_BLOCK, &set, &old_mask_) != 0) {
      throw_errno("sigprocmask");
    }
    fd_.reset(::signalfd(-1, &set, SFD_CLOEXEC | SFD_NONBLOCK));
    if (!fd_.valid()) {
      throw_errno("signalfd");
    }
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    ::sigaction(SIGPIPE, &ignore, &old_pipe_);
  }
  ~SignalChannel() {
    ::sigaction(SIGPIPE, &old_pipe_, nullptr);
    ::sigprocmask(SIG_SETMASK, &old_mask_, nullptr);
  }
  SignalChannel(const SignalChannel&) = delete;
  SignalChannel& operator=(const SignalChannel&) = delete;
  SignalChannel(SignalChannel&&) = delete;
  SignalChannel& operator=(SignalChannel&&) = delete;

  int fd() const { return fd_.get(); }

  // The signals received since the last call.
  std::vector<int> take() {
    std::vector<int> signals;
    signalfd_siginfo info{};
    while (::read(fd_.get(), &info, sizeof(info)) == static_cast<ssize_t>(sizeof(info))) {
      signals.push_back(static_cast<int>(info.ssi_signo));
    }
    return signals;
  }

 private:
  Fd fd_;
  sigset_t old_mask_{};
  struct sigaction old_pipe_ {};
};

enum class State {
  kWaitingRestart,  // not running; restart_at says when it starts
  kStarting,        // running, READY=1 not yet received (type notify)
  kRunning,         // running and up
  kStopping,        // running, a stop or kill signal has been sent
  kDone,            // ended and will not be started again
  kFailed,          // ended, failed permanently
};

enum class StopReason { kNone, kShutdown, kReadyTimeout, kWatchdog };

struct Stream {
  Fd fd;
  LineSplitter splitter;
  int out_fd = STDOUT_FILENO;
};

struct Service {
  const ServiceSpec* spec = nullptr;
  size_t index = 0;
  std::string executable;
  State state = State::kWaitingRestart;
  pid_t pid = 0;
  Stream out;
  Stream err;
  std::unique_ptr<NotifySocket> notify;
  int spawns = 0;
  int restarts = 0;     // consecutive
  bool up = false;      // this instance reported READY=1 (or is simple)
  bool was_up = false;  // some instance was up: counts for the launcher's own READY=1
  TimePoint up_at{};
  TimePoint last_keep_alive{};  // READY=1 or the last WATCHDOG=1 of this instance
  StopReason stop_reason = StopReason::kNone;
  std::optional<TimePoint> restart_at;
  std::optional<TimePoint> ready_deadline;
  std::optional<TimePoint> watchdog_deadline;
  std::optional<TimePoint> kill_deadline;

  bool alive() const { return pid > 0; }
  bool finished() const { return state == State::kDone || state == State::kFailed; }
  const std::string& name() const { return spec->name; }
  std::string with_pid() const { return " (pid " + std::to_string(pid) + ")"; }
};

class Supervisor {
 public:
  explicit Supervisor(const LaunchFile& file) : file_(file) {
    for (size_t i = 0; i < file.services.size(); ++i) {
      Service service;
      service.spec = &file.services[i];
      service.index = i;
      service.executable = resolve_executable(file, file.services[i]);
      service.restart_at = Clock::now();
      services_.push_back(std::move(service));
    }
    // Orphaned grandchildren are re-parented to the launcher, not to init, so it can reap them.
    ::prctl(PR_SET_CHILD_SUBREAPER, 1);
    own_watchdog_ = apo::watchdog_interval();
    if (own_watchdog_) {
      next_own_ping_ = Clock::now();
    }
  }

  int run() {
    while (!all_finished()) {
      poll_once();
    }
    reap_leftovers();
    std::string failed;
    for (const Service& service : services_) {
      if (service.state == State::kFailed) {
        failed += (failed.empty() ? "" : ", ") + service.name();
      }
    }
    if (!failed.empty()) {
      log("failed permanently: " + failed);
      return 1;
    }
    log(stopping_ ? "all services stopped" : "all services have exited");
    return 0;
  }

 private:
  enum class Source { kSignal, kNotify, kStdout, kStderr };

  bool all_finished() const {
    return std::all_of(services_.begin(), services_.end(),
                       [](const Service& s) { return s.finished(); });
  }

  void poll_once() {
    std::vector<pollfd> fds;
    std::vector<std::pair<Source, Service*>> sources;
    fds.push_back({signals_.fd(), POLLIN, 0});
    sources.emplace_back(Source::kSignal, nullptr);
    // Per child: output before notifications, so what it printed before READY=1 is shown first
    // when both are waiting.
    for (Service& service : services_) {
      if (service.out.fd.valid()) {
        fds.push_back({service.out.fd.get(), POLLIN, 0});
        sources.emplace_back(Source::kStdout, &service);
      }
      if (service.err.fd.valid()) {
        fds.push_back({service.err.fd.get(), POLLIN, 0});
        sources.emplace_back(Source::kStderr, &service);
      }
      if (service.notify) {
        fds.push_back({service.notify->fd(), POLLIN, 0});
        sources.emplace_back(Source::kNotify, &service);
      }
    }
    const int ready = ::poll(fds.data(), fds.size(), poll_timeout_ms());
    if (ready < 0 && errno != EINTR) {
      throw_errno("poll");
    }
    // Output and notifications first, exits last: a child's last words come before its death.
    bool signalled = false;
    for (size_t i = 0; ready > 0 && i < fds.size(); ++i) {
      if (fds[i].revents == 0) {
        continue;
      }
      auto [source, service] = sources[i];
      switch (source) {
        case Source::kSignal:
          signalled = true;
          break;
        case Source::kNotify:
          read_notify(*service);
          break;
        case Source::kStdout:
          read_stream(*service, service->out, false);
          break;
        case Source::kStderr:
          read_stream(*service, service->err, false);
          break;
      }
    }
    if (signalled) {
      for (const int signal : signals_.take()) {
        if (signal == SIGCHLD) {
          reap_children();
        } else {
          on_stop_request(signal);
        }
      }
    }
    on_timers(Clock::now());
    update_own_state();
  }

  int poll_timeout_ms() const {
    std::optional<TimePoint> next = next_own_ping_;
    const auto consider = [&next](const std::optional<TimePoint>& t) {
      if (t && (!next || *t < *next)) {
        next = t;
      }
    };
    for (const Service& service : services_) {
      if (service.state == State::kWaitingRestart && !stopping_) {
        consider(service.restart_at);
      }
      consider(service.ready_deadline);
      consider(service.watchdog_deadline);
      consider(service.kill_deadline);
    }
    if (!next) {
      return -1;
    }
    const auto wait = std::chrono::ceil<std::chrono::milliseconds>(*next - Clock::now());
    return static_cast<int>(std::clamp<long long>(wait.count(), 0, 60'000));
  }

  // --- starting ---------------------------------------------------------------------------

  void start(Service& service) {
    const ServiceSpec& spec = *service.spec;
    ++service.spawns;
    service.restart_at.reset();
    const std::string socket_path = runtime_dir_.path() + "/" + std::to_string(service.index) +
                                    "." + std::to_string(service.spawns) + ".sock";
    SpawnedChild child;
    try {
      service.notify = std::make_unique<NotifySocket>(socket_path);
      SpawnRequest request;
      request.executable = service.executable;
      request.argv = spec.command;
      request.environment = child_environment(service);
      request.set_watchdog_pid = spec.watchdog_s > 0.0;
      child = spawn_child(request);
    } catch (const std::system_error& e) {
      service.notify.reset();
      log(service.name() + " cannot be started: " + e.what());
      on_ended(service, "could not be started", false);
      return;
    }
    service.pid = child.pid;
    service.out.fd = std::move(child.stdout_read);
    service.out.out_fd = STDOUT_FILENO;
    service.err.fd = std::move(child.stderr_read);
    service.err.out_fd = STDERR_FILENO;
    service.up = false;
    service.stop_reason = StopReason::kNone;
    log(service.name() + " started" + service.with_pid());
    const TimePoint now = Clock::now();
    if (spec.type == ServiceType::kSimple) {
      mark_up(service, now);
    } else {
      service.state = State::kStarting;
      service.ready_deadline = now + from_seconds(spec.ready_timeout_s);
    }
  }

  std::vector<std::string> child_environment(const Service& service) const {
    Environment environment = file_.base_environment;
    for (const auto& [name, value] : service.spec->environment) {
      environment[name] = value;
    }
    environment["NOTIFY_SOCKET"] = service.notify->path();
    if (const auto it = environment.find("STATE_DIRECTORY");
        it == environment.end() || it->second.empty()) {
      // As systemd's StateDirectory=: where a service keeps what it needs after a restart. One
      // directory for the launcher's run (services name their files after themselves), removed
      // with it.
      const std::string state = runtime_dir_.path() + "/state";
      ::mkdir(state.c_str(), 0700);
      environment["STATE_DIRECTORY"] = state;
    }
    if (service.spec->watchdog_s > 0.0) {
      environment["WATCHDOG_USEC"] =
          std::to_string(std::llround(service.spec->watchdog_s * 1'000'000.0));
    }
    std::vector<std::string> assignments;
    assignments.reserve(environment.size());
    for (const auto& [name, value] : environment) {
      std::string assignment = name;
      assignment += '=';
      assignment += value;
      assignments.push_back(std::move(assignment));
    }
    return assignments;
  }

  void mark_up(Service& service, TimePoint now) {
    service.up = true;
    service.was_up = true;
    service.up_at = now;
    service.ready_deadline.reset();
    if (service.state == State::kStarting || service.state == State::kWaitingRestart) {
      service.state = State::kRunning;
    }
    if (service.spec->watchdog_s > 0.0) {
      service.last_keep_alive = now;
      service.watchdog_deadline = now + from_seconds(service.spec->watchdog_s);
    }
  }

  // --- input --------------------------------------------------------------------------------

  void read_stream(Service& service, Stream& stream, bool drain) {
    char buffer[65536];
    while (stream.fd.valid()) {
      const ssize_t n = ::read(stream.fd.get(), buffer, sizeof(buffer));
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n <= 0) {
        if (n == 0 || errno != EAGAIN) {
          close_stream(service, stream);
        }
        return;
      }
      stream.splitter.feed(std::string_view(buffer, static_cast<size_t>(n)),
                           [&](std::string_view line) { relay(service, stream, line); });
      if (!drain) {
        return;  // one chunk per wake-up keeps a chatty child from starving the others
      }
    }
  }

  void close_stream(Service& service, Stream& stream) {
    stream.splitter.flush([&](std::string_view line) { relay(service, stream, line); });
    stream.fd.reset();
  }

  static void relay(const Service& service, const Stream& stream, std::string_view line) {
    std::string text;
    text.reserve(service.name().size() + line.size() + 4);
    text += '[';
    text += service.name();
    text += "] ";
    text += line;
    text += '\n';
    write_all(stream.out_fd, text);
  }

  void read_notify(Service& service) {
    if (!service.notify) {
      return;
    }
    const TimePoint now = Clock::now();
    for (const std::string& message : service.notify->receive_all()) {
      for (const auto& [key, value] : parse_notify_message(message)) {
        on_notify(service, key, value, now);
      }
    }
  }

  void on_notify(Service& service, const std::string& key, const std::string& value,
                 TimePoint now) {
    if (key == "READY" && value == "1") {
      if (!service.up && service.state != State::kStopping) {
        mark_up(service, now);
        log(service.name() + " ready" + service.with_pid());
      }
    } else if (key == "STOPPING" && value == "1") {
      log(service.name() + " stopping" + service.with_pid());
    } else if (key == "STATUS") {
      log(service.name() + " status: " + value);
    } else if (key == "ERRNO") {
      log(service.name() + " reports errno " + value);
    } else if (key == "WATCHDOG" && value == "1") {
      if (service.watchdog_deadline) {
        service.last_keep_alive = now;
        service.watchdog_deadline = now + from_seconds(service.spec->watchdog_s);
      }
    } else if (key == "WATCHDOG" && value == "trigger") {
      if (service.alive() && service.state != State::kStopping) {
        log("watchdog: " + service.name() +
            " asked for a watchdog failure (WATCHDOG=trigger); killed" + service.with_pid());
        kill_for_watchdog(service, now);
      }
    }
  }

  // --- stopping -----------------------------------------------------------------------------

  // Signals the child's whole process group. The leader is not yet reaped (at worst a zombie),
  // so the group id cannot have been reused.
  static void signal_group(const Service& service, int signal) {
    if (::kill(-service.pid, signal) != 0 && errno == ESRCH) {
      ::kill(service.pid, signal);
    }
  }

  void stop(Service& service, StopReason reason, int signal, TimePoint now) {
    service.stop_reason = reason;
    service.state = State::kStopping;
    service.ready_deadline.reset();
    service.watchdog_deadline.reset();
    service.kill_deadline = now + from_seconds(service.spec->stop_timeout_s);
    signal_group(service, signal);
  }

  // A hung service is killed at once: SIGKILL is the one signal a stopped (SIGSTOP) or wedged
  // process cannot hold off. Its exit then counts as a failure and the restart policy applies.
  void kill_for_watchdog(Service& service, TimePoint now) {
    stop(service, StopReason::kWatchdog, SIGKILL, now);
    service.kill_deadline.reset();
  }

  void on_stop_request(int signal) {
    const TimePoint now = Clock::now();
    if (stopping_) {
      log("received " + signal_name(signal) + " again, killing what is left");
      for (Service& service : services_) {
        if (service.alive()) {
          signal_group(service, SIGKILL);
          service.kill_deadline.reset();
        }
      }
      return;
    }
    stopping_ = true;
    apo::notify_stopping();
    size_t running = 0;
    for (Service& service : services_) {
      running += service.alive() ? 1 : 0;
    }
    log("received " + signal_name(signal) + ", stopping " + std::to_string(running) +
        (running == 1 ? " service" : " services"));
    for (Service& service : services_) {
      if (service.state == State::kWaitingRestart) {
        service.state = State::kDone;
        service.restart_at.reset();
      } else if (service.alive() && service.state != State::kStopping) {
        stop(service, StopReason::kShutdown, service.spec->stop_signal, now);
      } else if (service.alive()) {
        service.stop_reason = StopReason::kShutdown;  // keep its kill deadline
      }
    }
  }

  void on_timers(TimePoint now) {
    for (Service& service : services_) {
      const ServiceSpec& spec = *service.spec;
      if (service.state == State::kWaitingRestart && !stopping_ && service.restart_at &&
          *service.restart_at <= now) {
        start(service);
      } else if (service.state == State::kStarting && service.ready_deadline &&
                 *service.ready_deadline <= now) {
        log(service.name() + " not ready within " + format_seconds(spec.ready_timeout_s) +
            " s, stopping it" + service.with_pid());
        stop(service, StopReason::kReadyTimeout, spec.stop_signal, now);
      } else if (service.state == State::kRunning && service.watchdog_deadline &&
                 *service.watchdog_deadline <= now) {
        const double silent_s =
            std::chrono::duration<double>(now - service.last_keep_alive).count();
        log("watchdog: " + service.name() + " sent no keep-alive for " + format_tenths(silent_s) +
            " s; killed" + service.with_pid());
        kill_for_watchdog(service, now);
      } else if (service.state == State::kStopping && service.kill_deadline &&
                 *service.kill_deadline <= now) {
        log(service.name() + " did not stop within " + format_seconds(spec.stop_timeout_s) +
            " s, sending SIGKILL" + service.with_pid());
        signal_group(service, SIGKILL);
        service.kill_deadline.reset();
      }
    }
    if (next_own_ping_ && *next_own_ping_ <= now) {
      apo::notify_watchdog();
      next_own_ping_ = now + *own_watchdog_ / 2;
    }
  }

  // --- exits --------------------------------------------------------------------------------

  void reap_children() {
    while (true) {
      siginfo_t info{};
      // Peek first (WNOWAIT): the group is signalled while its leader still holds the pgid.
      if (::waitid(P_ALL, 0, &info, WEXITED | WNOHANG | WNOWAIT) != 0 || info.si_pid == 0) {
        return;
      }
      const pid_t pid = info.si_pid;
      Service* owner = nullptr;
      for (Service& service : services_) {
        if (service.pid == pid) {
          owner = &service;
        }
      }
      if (owner != nullptr) {
        // Whatever the main process left behind in its group is stopped with it (as systemd
        // stops the rest of a unit's control group).
        ::kill(-pid, SIGTERM);
      }
      int status = 0;
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      if (owner != nullptr) {
        on_exit(*owner, status);
      }
    }
  }

  void on_exit(Service& service, int status) {
    // Drain what the child said before it died, then forget the instance.
    read_stream(service, service.out, true);
    read_stream(service, service.err, true);
    read_notify(service);
    close_stream(service, service.out);
    close_stream(service, service.err);
    service.notify.reset();
    const pid_t pid = service.pid;
    service.pid = 0;
    service.ready_deadline.reset();
    service.watchdog_deadline.reset();
    service.kill_deadline.reset();

    const std::string how = describe_status(status);
    if (stopping_) {
      const bool killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
      log(service.name() + (killed ? " killed" : " stopped") + " (pid " + std::to_string(pid) +
          ", " + how + ")");
      service.state = State::kDone;
      return;
    }
    bool clean = (WIFEXITED(status) && WEXITSTATUS(status) == 0) ||
                 (WIFSIGNALED(status) && is_clean_signal(WTERMSIG(status)));
    if (service.stop_reason == StopReason::kReadyTimeout ||
        service.stop_reason == StopReason::kWatchdog) {
      clean = false;
    }
    on_ended(service, "exited with " + how, clean);
  }

  // Decides what happens to a service whose instance ended (or could not start); `what`
  // says which, e.g. "exited with signal 11".
  void on_ended(Service& service, const std::string& what, bool clean) {
    const ServiceSpec& spec = *service.spec;
    const TimePoint now = Clock::now();
    if (service.up && now - service.up_at >= from_seconds(spec.restart_reset_s)) {
      service.restarts = 0;
    }
    service.up = false;
    const bool restart = spec.restart == RestartPolicy::kAlways ||
                         (spec.restart == RestartPolicy::kOnFailure && !clean);
    if (!restart) {
      service.state = clean ? State::kDone : State::kFailed;
      log(service.name() + " " + what + (clean ? "" : ", not restarting (restart: never)"));
      return;
    }
    if (service.restarts >= spec.max_restarts) {
      service.state = State::kFailed;
      log(service.name() + " " + what + ", giving up after " + std::to_string(service.restarts) +
          " restarts");
      return;
    }
    ++service.restarts;
    const double delay =
        std::min(spec.restart_backoff_max_s,
                 spec.restart_backoff_initial_s * std::pow(2.0, service.restarts - 1));
    service.state = State::kWaitingRestart;
    service.restart_at = now + from_seconds(delay);
    log(service.name() + " " + what + ", restarting in " + format_seconds(delay) + " s (" +
        std::to_string(service.restarts) + "/" + std::to_string(spec.max_restarts) + ")");
  }

  // Grandchildren that outlived their group's leader were re-parented here: end them and reap
  // them, with a bound so that an unkillable one cannot hang the launcher.
  void reap_leftovers() {
    const auto deadline = Clock::now() + std::chrono::seconds(2);
    bool killed = false;
    while (Clock::now() < deadline) {
      int status = 0;
      const pid_t pid = ::waitpid(-1, &status, WNOHANG);
      if (pid < 0) {
        return;  // ECHILD: nothing left
      }
      if (pid > 0) {
        continue;
      }
      if (!killed) {
        for (const pid_t child : direct_children()) {
          ::kill(child, SIGKILL);
        }
        killed = true;
      }
      pollfd pfd{signals_.fd(), POLLIN, 0};
      ::poll(&pfd, 1, 100);
      signals_.take();
    }
  }

  // This process's unreaped children, from /proc (their pids cannot be reused until reaped).
  static std::vector<pid_t> direct_children() {
    std::vector<pid_t> children;
    std::error_code error;
    for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", error)) {
      std::ifstream in(task.path() / "children");
      pid_t pid = 0;
      while (in >> pid) {
        children.push_back(pid);
      }
    }
    return children;
  }

  // --- the launcher's own supervisor ---------------------------------------------------------

  void update_own_state() {
    size_t up = 0;
    bool settled = true;
    for (const Service& service : services_) {
      up += service.up ? 1 : 0;
      settled = settled && (service.was_up || service.finished());
    }
    if (settled && !own_ready_sent_ && !stopping_) {
      apo::notify_ready();
      own_ready_sent_ = true;
    }
    const std::string status =
        std::to_string(up) + " of " + std::to_string(services_.size()) + " services up";
    if (status != own_status_) {
      apo::notify_status(status);
      own_status_ = status;
    }
  }

  const LaunchFile& file_;
  std::vector<Service> services_;
  RuntimeDirectory runtime_dir_;
  SignalChannel signals_;
  bool stopping_ = false;
  bool own_ready_sent_ = false;
  std::string own_status_;
  std::optional<std::chrono::microseconds> own_watchdog_;
  std::optional<TimePoint> next_own_ping_;
};

}  // namespace

std::string resolve_executable(const LaunchFile& file, const ServiceSpec& spec) {
  std::string search_path = "/usr/local/bin:/usr/bin:/bin";
  if (const auto it = file.base_environment.find("PATH"); it != file.base_environment.end()) {
    search_path = it->second;
  }
  for (const auto& [name, value] : spec.environment) {
    if (name == "PATH") {
      search_path = value;
    }
  }
  const std::string& program = spec.command.front();
  if (auto found = find_executable(program, search_path)) {
    return *found;
  }
  const std::string where = program.find('/') != std::string::npos ? "" : " in PATH";
  throw LaunchFileError(file.path.string() + ": " + spec.key + ".command[0]: \"" + program +
                        "\" is not an executable file" + where);
}

int supervise(const LaunchFile& file) {
  Supervisor supervisor(file);
  return supervisor.run();
}

}  // namespace apo::launch
