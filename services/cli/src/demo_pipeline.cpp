#include "demo_pipeline.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iostream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <thread>

#include <sys/prctl.h>
#include <sys/wait.h>

#include "apo/launch/supervisor.hpp"

namespace apo::cli {
namespace {

constexpr std::size_t kRecentLines = 40;
constexpr std::string_view kSupervisorPrefix = "[launch] ";

[[noreturn]] void throw_errno(const std::string& what) {
  throw std::system_error(errno, std::generic_category(), what);
}

int decode_status(int status) {
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string describe(int status) {
  if (WIFEXITED(status)) {
    return "exited with status " + std::to_string(WEXITSTATUS(status));
  }
  return "was killed by signal " + std::to_string(WTERMSIG(status));
}

// "... (pid 4242)" -> 4242.
pid_t pid_in(std::string_view text) {
  const std::size_t at = text.rfind("(pid ");
  if (at == std::string_view::npos) {
    return 0;
  }
  pid_t pid = 0;
  for (std::size_t i = at + 5; i < text.size() && text[i] >= '0' && text[i] <= '9'; ++i) {
    pid = pid * 10 + (text[i] - '0');
  }
  return pid;
}

}  // namespace

PipelineProcesses::PipelineProcesses(const launch::LaunchFile& file,
                                     const std::filesystem::path& log_file)
    : log_path_(log_file), log_(log_file) {
  if (!log_) {
    throw std::runtime_error("cannot write " + log_file.string());
  }
  for (const launch::ServiceSpec& spec : file.services) {
    names_.push_back(spec.name);
    simple_[spec.name] = spec.type == launch::ServiceType::kSimple;
    ready_[spec.name] = false;
  }
  std::sort(names_.begin(), names_.end(),
            [](const std::string& a, const std::string& b) { return a.size() > b.size(); });

  int out[2];
  int err[2];
  if (::pipe2(out, O_CLOEXEC) != 0) {
    throw_errno("pipe2");
  }
  if (::pipe2(err, O_CLOEXEC) != 0) {
    ::close(out[0]);
    ::close(out[1]);
    throw_errno("pipe2");
  }
  std::cout.flush();
  std::cerr.flush();
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) {
    const int error = errno;
    for (const int fd : {out[0], out[1], err[0], err[1]}) {
      ::close(fd);
    }
    errno = error;
    throw_errno("fork");
  }
  if (pid_ == 0) {
    // The supervisor: single-threaded (the demo has no threads yet), so ordinary code is fine.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    ::prctl(PR_SET_NAME, "apo launch");  // for ps and top; the command line stays the demo's
    if (::getppid() != parent) {
      _exit(1);
    }
    ::setpgid(0, 0);
    ::dup2(out[1], STDOUT_FILENO);
    ::dup2(err[1], STDERR_FILENO);
    int status = 1;
    try {
      status = launch::supervise(file);
    } catch (const std::exception& e) {
      std::cerr << "[launch] " << e.what() << std::endl;
    }
    std::cout.flush();
    _exit(status);
  }
  ::setpgid(pid_, pid_);
  ::close(out[1]);
  ::close(err[1]);
  out_fd_ = out[0];
  err_fd_ = err[0];
  for (const int fd : {out_fd_, err_fd_}) {
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  }
}

PipelineProcesses::~PipelineProcesses() {
  stop(std::chrono::seconds(15));
  for (const int fd : {out_fd_, err_fd_}) {
    if (fd >= 0) {
      ::close(fd);
    }
  }
}

bool PipelineProcesses::all_ready() const {
  return std::all_of(ready_.begin(), ready_.end(), [](const auto& r) { return r.second; });
}

std::vector<std::string> PipelineProcesses::recent_output(const std::string& service) const {
  const auto found = recent_.find(service);
  return found == recent_.end()
             ? std::vector<std::string>{}
             : std::vector<std::string>(found->second.begin(), found->second.end());
}

std::vector<PipelineEvent> PipelineProcesses::poll() {
  std::vector<PipelineEvent> events;
  read_pipe(out_fd_, out_buffer_, false, events);
  read_pipe(err_fd_, err_buffer_, true, events);
  check_exit(events);
  return events;
}

void PipelineProcesses::read_pipe(int& fd, std::string& buffer, bool is_stderr,
                                  std::vector<PipelineEvent>& out) {
  if (fd < 0) {
    return;
  }
  char chunk[65536];
  for (;;) {
    const ssize_t got = ::read(fd, chunk, sizeof(chunk));
    if (got > 0) {
      buffer.append(chunk, static_cast<std::size_t>(got));
      continue;
    }
    if (got < 0 && errno == EINTR) {
      continue;
    }
    if (got == 0) {  // the supervisor and every service closed it
      ::close(fd);
      fd = -1;
      if (!buffer.empty()) {
        buffer += '\n';
      }
    }
    break;  // EAGAIN: nothing more for now
  }
  std::size_t start = 0;
  for (std::size_t nl = buffer.find('\n'); nl != std::string::npos; nl = buffer.find('\n', start)) {
    on_line(buffer.substr(start, nl - start), is_stderr, out);
    start = nl + 1;
  }
  buffer.erase(0, start);
}

void PipelineProcesses::on_line(const std::string& line, bool is_stderr,
                                std::vector<PipelineEvent>& out) {
  log_ << line << '\n';
  log_.flush();
  if (echo_) {
    std::cerr << line << '\n';
  }
  if (is_stderr && line.starts_with(kSupervisorPrefix)) {
    on_supervisor_message(line.substr(kSupervisorPrefix.size()), out);
    return;
  }
  for (const std::string& name : names_) {
    if (line.size() >= name.size() + 2 && line[0] == '[' &&
        line.compare(1, name.size(), name) == 0 && line[name.size() + 1] == ']') {
      std::deque<std::string>& recent = recent_[name];
      recent.push_back(line.substr(std::min(line.size(), name.size() + 3)));
      if (recent.size() > kRecentLines) {
        recent.pop_front();
      }
      return;
    }
  }
}

void PipelineProcesses::on_supervisor_message(const std::string& text,
                                              std::vector<PipelineEvent>& out) {
  for (const std::string& name : names_) {
    if (!text.starts_with(name + " ")) {
      continue;
    }
    const std::string_view what = std::string_view(text).substr(name.size() + 1);
    const pid_t pid = pid_in(what);
    if (what.starts_with("started")) {
      service_pids_[name] = pid;
      out.push_back({PipelineEvent::Kind::kStarted, name, pid, text});
      if (simple_[name]) {
        ready_[name] = true;
        out.push_back({PipelineEvent::Kind::kReady, name, pid, text});
      }
    } else if (what.starts_with("ready")) {
      ready_[name] = true;
      out.push_back({PipelineEvent::Kind::kReady, name, pid, text});
    } else if (what.starts_with("status:") || what.starts_with("stopping") ||
               what.starts_with("reports errno")) {
      // informational
    } else if (!stopping_) {
      // exited, killed, not ready in time, watchdog timeout, cannot be started, ...
      ready_[name] = false;
      out.push_back({PipelineEvent::Kind::kEnded, name, pid, text});
    }
    return;
  }
}

void PipelineProcesses::check_exit(std::vector<PipelineEvent>& out) {
  if (exit_status_ || pid_ <= 0) {
    return;
  }
  int status = 0;
  const pid_t got = ::waitpid(pid_, &status, WNOHANG);
  if (got != pid_) {
    return;
  }
  exit_status_ = decode_status(status);
  if (!stopping_) {
    out.push_back({PipelineEvent::Kind::kGone, "", pid_,
                   "the supervisor (pid " + std::to_string(pid_) + ") " + describe(status)});
  }
}

int PipelineProcesses::stop(std::chrono::milliseconds timeout) {
  if (pid_ <= 0) {
    return 0;
  }
  if (!exit_status_) {
    if (!stopping_) {
      stopping_ = true;
      ::kill(pid_, SIGTERM);
    }
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    bool killed = false;
    std::vector<PipelineEvent> ignored;
    while (!exit_status_) {
      pollfd fds[2] = {{out_fd_, POLLIN, 0}, {err_fd_, POLLIN, 0}};
      ::poll(fds, 2, 20);
      read_pipe(out_fd_, out_buffer_, false, ignored);
      read_pipe(err_fd_, err_buffer_, true, ignored);
      check_exit(ignored);
      if (!exit_status_ && !killed && std::chrono::steady_clock::now() >= deadline) {
        // The services get SIGTERM from their parent-death signal.
        ::kill(pid_, SIGKILL);
        killed = true;
      }
    }
  }
  stopping_ = true;
  // What is left in the pipes (the supervisor's last words).
  std::vector<PipelineEvent> ignored;
  read_pipe(out_fd_, out_buffer_, false, ignored);
  read_pipe(err_fd_, err_buffer_, true, ignored);
  return *exit_status_;
}

}  // namespace apo::cli
