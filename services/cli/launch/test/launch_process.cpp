#include "launch_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <sys/wait.h>
// glibc 2.36's <sys/pidfd.h> lacks __BEGIN_DECLS: without this its functions get C++ linkage.
extern "C" {
#include <sys/pidfd.h>
}

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace apo::launch::testing {
namespace {

using Clock = std::chrono::steady_clock;

int decode_status(int status) {
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::chrono::milliseconds remaining(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return left.count() > 0 ? left : std::chrono::milliseconds(0);
}

}  // namespace

std::string launcher_path() { return APO_LAUNCH_EXECUTABLE; }

CapturedProcess::CapturedProcess(
    const std::vector<std::string>& argv,
    const std::vector<std::pair<std::string, std::string>>& environment) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    throw std::system_error(errno, std::generic_category(), "pipe2");
  }
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& arg : argv) {
    args.push_back(const_cast<char*>(arg.c_str()));
  }
  args.push_back(nullptr);
  pid_ = ::fork();
  if (pid_ < 0) {
    throw std::system_error(errno, std::generic_category(), "fork");
  }
  if (pid_ == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::dup2(fds[1], STDERR_FILENO);
    for (const auto& [name, value] : environment) {
      ::setenv(name.c_str(), value.c_str(), 1);
    }
    ::execv(args[0], args.data());
    _exit(127);
  }
  ::close(fds[1]);
  output_fd_ = fds[0];
  ::fcntl(output_fd_, F_SETFL, ::fcntl(output_fd_, F_GETFL) | O_NONBLOCK);
  pid_fd_ = ::pidfd_open(pid_, 0);
  if (pid_fd_ < 0) {
    throw std::system_error(errno, std::generic_category(), "pidfd_open");
  }
}

CapturedProcess::~CapturedProcess() {
  if (!exit_status_) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  if (output_fd_ >= 0) {
    ::close(output_fd_);
  }
  ::close(pid_fd_);
}

void CapturedProcess::pump(std::chrono::milliseconds timeout) {
  pollfd fds[2] = {{output_fd_, POLLIN, 0}, {exit_status_ ? -1 : pid_fd_, POLLIN, 0}};
  if (output_fd_ < 0 && exit_status_) {
    return;
  }
  if (::poll(fds, 2, static_cast<int>(timeout.count())) <= 0) {
    return;
  }
  if (output_fd_ >= 0 && fds[0].revents != 0) {
    char buffer[65536];
    const ssize_t n = ::read(output_fd_, buffer, sizeof(buffer));
    if (n > 0) {
      partial_.append(buffer, static_cast<size_t>(n));
      size_t newline = 0;
      while ((newline = partial_.find('\n')) != std::string::npos) {
        lines_.push_back(partial_.substr(0, newline));
        partial_.erase(0, newline + 1);
      }
    } else if (n == 0 || errno != EAGAIN) {
      if (!partial_.empty()) {
        lines_.push_back(partial_);
        partial_.clear();
      }
      ::close(output_fd_);
      output_fd_ = -1;
    }
  }
  if (!exit_status_ && fds[1].revents != 0) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      exit_status_ = decode_status(status);
    }
  }
}

std::optional<std::string> CapturedProcess::wait_for_line(
    const std::function<bool(std::string_view)>& predicate, std::chrono::milliseconds timeout,
    size_t from) {
  const auto deadline = Clock::now() + timeout;
  size_t checked = from;
  while (true) {
    for (; checked < lines_.size(); ++checked) {
      if (predicate(lines_[checked])) {
        return lines_[checked];
      }
    }
    if ((exit_status_ && output_fd_ < 0) || Clock::now() >= deadline) {
      return std::nullopt;
    }
    pump(remaining(deadline));
  }
}

std::optional<std::string> CapturedProcess::wait_for(std::string_view text,
                                                     std::chrono::milliseconds timeout) {
  return wait_for_line(
      [text](std::string_view line) { return line.find(text) != std::string_view::npos; }, timeout);
}

bool CapturedProcess::wait_for_count(std::string_view text, size_t count,
                                     std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (this->count(text) < count) {
    if ((exit_status_ && output_fd_ < 0) || Clock::now() >= deadline) {
      return false;
    }
    pump(remaining(deadline));
  }
  return true;
}

size_t CapturedProcess::count(std::string_view text) const {
  size_t n = 0;
  for (const std::string& line : lines_) {
    n += line.find(text) != std::string::npos ? 1 : 0;
  }
  return n;
}

std::optional<int> CapturedProcess::wait_exit(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!exit_status_ || output_fd_ >= 0) {
    if (Clock::now() >= deadline) {
      return std::nullopt;
    }
    pump(remaining(deadline));
  }
  return exit_status_;
}

void CapturedProcess::send_signal(int signal) const {
  if (!exit_status_) {
    ::pidfd_send_signal(pid_fd_, signal, nullptr, 0);
  }
}

std::string CapturedProcess::output() const {
  std::string text;
  for (const std::string& line : lines_) {
    text += line + '\n';
  }
  return text + partial_;
}

bool wait_gone(pid_t pid, std::chrono::milliseconds timeout) {
  const int fd = ::pidfd_open(pid, 0);
  if (fd < 0) {
    return errno == ESRCH;
  }
  pollfd pfd{fd, POLLIN, 0};
  const bool exited = ::poll(&pfd, 1, static_cast<int>(timeout.count())) == 1;
  ::close(fd);
  if (exited) {
    int status = 0;
    ::waitpid(pid, &status, WNOHANG);  // reaps it if it was re-parented to us
  }
  return exited;
}

std::vector<pid_t> read_pids(const std::filesystem::path& file) {
  std::vector<pid_t> pids;
  std::ifstream in(file);
  pid_t pid = 0;
  while (in >> pid) {
    pids.push_back(pid);
  }
  return pids;
}

pid_t pid_in_line(std::string_view line) {
  const size_t at = line.rfind("(pid ");
  if (at == std::string_view::npos) {
    return -1;
  }
  return static_cast<pid_t>(std::atol(std::string(line.substr(at + 5)).c_str()));
}

}  // namespace apo::launch::testing
