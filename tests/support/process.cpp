#include "process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include <sys/wait.h>

namespace apo::testing {

using Clock = std::chrono::steady_clock;

Process::Process(std::vector<std::string> argv, std::map<std::string, std::string> env) {
  int out[2];
  int err[2];
  if (pipe2(out, O_CLOEXEC) != 0 || pipe2(err, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  }
  pid_ = fork();
  if (pid_ < 0) {
    throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid_ == 0) {
    dup2(out[1], STDOUT_FILENO);
    dup2(err[1], STDERR_FILENO);
    for (const auto& [key, value] : env) {
      setenv(key.c_str(), value.c_str(), 1);
    }
    std::vector<char*> args;
    for (auto& a : argv) {
      args.push_back(a.data());
    }
    args.push_back(nullptr);
    execv(args[0], args.data());
    dprintf(STDERR_FILENO, "exec %s: %s\n", args[0], std::strerror(errno));
    _exit(127);
  }
  close(out[1]);
  close(err[1]);
  out_fd_ = out[0];
  err_fd_ = err[0];
}

Process::~Process() {
  if (!exit_status_) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
  if (out_fd_ >= 0) {
    close(out_fd_);
  }
  if (err_fd_ >= 0) {
    close(err_fd_);
  }
}

bool Process::pump(std::chrono::milliseconds timeout) {
  pollfd fds[2] = {{out_fd_, POLLIN, 0}, {err_fd_, POLLIN, 0}};
  const int n = (out_fd_ >= 0 ? 1 : 0) + (err_fd_ >= 0 ? 1 : 0);
  if (n == 0) {
    return false;
  }
  if (poll(fds, 2, static_cast<int>(timeout.count())) <= 0) {
    return true;
  }
  char buffer[65536];
  for (int i = 0; i < 2; ++i) {
    int& fd = i == 0 ? out_fd_ : err_fd_;
    if (fd < 0 || (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) {
      continue;
    }
    const ssize_t got = read(fd, buffer, sizeof(buffer));
    if (got <= 0) {
      close(fd);
      fd = -1;
      continue;
    }
    (i == 0 ? out_buffer_ : stderr_).append(buffer, static_cast<std::size_t>(got));
  }
  return true;
}

std::optional<std::string> Process::read_line(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (true) {
    if (const auto nl = out_buffer_.find('\n'); nl != std::string::npos) {
      std::string line = out_buffer_.substr(0, nl);
      out_buffer_.erase(0, nl + 1);
      return line;
    }
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0 || (out_fd_ < 0 && err_fd_ < 0)) {
      return std::nullopt;
    }
    if (!pump(left)) {
      return std::nullopt;
    }
  }
}

std::optional<std::string> Process::wait_for_line(
    const std::function<bool(const std::string&)>& pred, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (true) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) {
      return std::nullopt;
    }
    auto line = read_line(left);
    if (!line) {
      return std::nullopt;
    }
    if (pred(*line)) {
      return line;
    }
  }
}

bool Process::wait_for_stderr(const std::string& text, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (stderr_.find(text) == std::string::npos) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0 || !pump(left)) {
      return stderr_.find(text) != std::string::npos;
    }
  }
  return true;
}

void Process::signal(int sig) {
  if (!exit_status_) {
    kill(pid_, sig);
  }
}

std::optional<int> Process::wait(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!exit_status_) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      break;
    }
    if (Clock::now() >= deadline) {
      return std::nullopt;
    }
    pump(std::chrono::milliseconds(10));  // keep draining so the child never blocks on a pipe
  }
  // Collect what the child wrote before it ended (bounded: a grandchild may hold the pipes).
  for (int i = 0; i < 50 && (out_fd_ >= 0 || err_fd_ >= 0); ++i) {
    pump(std::chrono::milliseconds(10));
  }
  return exit_status_;
}

int test_domain() { return 1 + static_cast<int>(getpid() % 200); }

std::string bin_dir() {
  const char* dir = std::getenv("APO_BIN_DIR");
  if (dir == nullptr) {
    throw std::runtime_error("APO_BIN_DIR is not set (run the tests through ctest)");
  }
  return dir;
}

}  // namespace apo::testing
