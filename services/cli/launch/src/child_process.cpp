#include "child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

#include <sys/prctl.h>
#include <sys/stat.h>

namespace apo::launch {
namespace {

constexpr std::string_view kWatchdogPid = "WATCHDOG_PID=";

bool is_executable_file(const std::string& path) {
  struct stat info {};
  return ::stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode) &&
         ::access(path.c_str(), X_OK) == 0;
}

// Async-signal-safe decimal formatting for the child between fork and exec.
char* format_decimal(long value, char* out) {
  char digits[24];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value > 0 && n < 23);
  while (n > 0) {
    *out++ = digits[--n];
  }
  *out = '\0';
  return out;
}

[[noreturn]] void exec_child(const SpawnRequest& request, char* const* argv, char* const* envp,
                             char* watchdog_pid_digits, pid_t parent, int stdin_fd, int stdout_fd,
                             int stderr_fd) {
  // Only async-signal-safe calls from here on.
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (::getppid() != parent) {
    _exit(127);  // the launcher died before the death signal was armed
  }
  ::setpgid(0, 0);
  if (::dup2(stdin_fd, STDIN_FILENO) < 0 || ::dup2(stdout_fd, STDOUT_FILENO) < 0 ||
      ::dup2(stderr_fd, STDERR_FILENO) < 0) {
    _exit(127);
  }
  // The launcher blocks the signals it reads through a signalfd and ignores SIGPIPE; masks and
  // ignored dispositions survive exec, so hand the child a clean slate.
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  for (const int signal : {SIGPIPE, SIGINT, SIGTERM, SIGHUP, SIGCHLD}) {
    ::sigaction(signal, &default_action, nullptr);
  }
  sigset_t none;
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
  if (watchdog_pid_digits != nullptr) {
    format_decimal(static_cast<long>(::getpid()), watchdog_pid_digits);
  }
  ::execve(request.executable.c_str(), argv, envp);
  const int error = errno;
  char message[64] = "[launch] exec failed, errno ";
  char* end = format_decimal(error, message + std::strlen(message));
  *end++ = '\n';
  (void)!::write(STDERR_FILENO, message, static_cast<size_t>(end - message));
  _exit(127);
}

}  // namespace

SpawnedChild spawn_child(const SpawnRequest& request) {
  // Everything the child needs is built before fork: after it only async-signal-safe calls.
  std::vector<char*> argv;
  for (const std::string& arg : request.argv) {
    argv.push_back(const_cast<char*>(arg.c_str()));
  }
  argv.push_back(nullptr);
  std::vector<char*> envp;
  for (const std::string& assignment : request.environment) {
    envp.push_back(const_cast<char*>(assignment.c_str()));
  }
  std::array<char, 48> watchdog_pid{};
  char* watchdog_pid_digits = nullptr;
  if (request.set_watchdog_pid) {
    std::memcpy(watchdog_pid.data(), kWatchdogPid.data(), kWatchdogPid.size());
    watchdog_pid_digits = watchdog_pid.data() + kWatchdogPid.size();
    envp.push_back(watchdog_pid.data());
  }
  envp.push_back(nullptr);

  int out[2];
  int err[2];
  if (::pipe2(out, O_CLOEXEC) != 0) {
    throw_errno("pipe2");
  }
  Fd out_read(out[0]);
  Fd out_write(out[1]);
  if (::pipe2(err, O_CLOEXEC) != 0) {
    throw_errno("pipe2");
  }
  Fd err_read(err[0]);
  Fd err_write(err[1]);
  const Fd dev_null(::open("/dev/null", O_RDONLY | O_CLOEXEC));
  if (!dev_null.valid()) {
    throw_errno("open /dev/null");
  }

  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    throw_errno("fork");
  }
  if (pid == 0) {
    exec_child(request, argv.data(), envp.data(), watchdog_pid_digits, parent, dev_null.get(),
               out_write.get(), err_write.get());
  }
  // Also from this side, so that the group exists as soon as fork returns (whichever runs
  // first); EACCES once the child has exec'd is expected.
  ::setpgid(pid, pid);
  for (const int fd : {out_read.get(), err_read.get()}) {
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  }
  SpawnedChild child;
  child.pid = pid;
  child.stdout_read = std::move(out_read);
  child.stderr_read = std::move(err_read);
  return child;
}

std::optional<std::string> find_executable(const std::string& name,
                                           const std::string& search_path) {
  if (name.find('/') != std::string::npos) {
    return is_executable_file(name) ? std::optional<std::string>(name) : std::nullopt;
  }
  size_t begin = 0;
  while (begin <= search_path.size()) {
    size_t end = search_path.find(':', begin);
    if (end == std::string::npos) {
      end = search_path.size();
    }
    const std::string dir = search_path.substr(begin, end - begin);
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + name;
    if (is_executable_file(candidate)) {
      return candidate;
    }
    begin = end + 1;
  }
  return std::nullopt;
}

}  // namespace apo::launch
