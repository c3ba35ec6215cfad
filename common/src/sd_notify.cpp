#include "apo/common/sd_notify.hpp"

#include <errno.h>
#include <stddef.h>
#include <unistd.h>

#include <charconv>
#include <cstdlib>
#include <cstring>
#include <string>

#include <sys/socket.h>
#include <sys/un.h>

namespace apo {
namespace {

// Parses a non-empty decimal string that must be consumed whole.
template <typename Int>
std::optional<Int> parse_decimal(const char* text) {
  if (text == nullptr || *text == '\0') {
    return std::nullopt;
  }
  const char* end = text + std::strlen(text);
  Int value{};
  const auto [ptr, ec] = std::from_chars(text, end, value);
  if (ec != std::errc{} || ptr != end) {
    return std::nullopt;
  }
  return value;
}

// Closes the socket on every return path.
class Socket {
 public:
  Socket() : fd_(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0)) {}
  ~Socket() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  Socket(Socket&&) = delete;
  Socket& operator=(Socket&&) = delete;
  int fd() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

bool sd_notify_send(std::string_view state) {
  const char* address = std::getenv("NOTIFY_SOCKET");
  if (address == nullptr || *address == '\0') {
    return false;
  }
  const std::string_view name(address);
  // Only absolute paths and abstract names: a relative path would depend on the working directory.
  if ((name.front() != '/' && name.front() != '@') || name.size() < 2) {
    return false;
  }

  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (name.size() > sizeof(addr.sun_path) - (name.front() == '/' ? 1 : 0)) {
    return false;
  }
  std::memcpy(addr.sun_path, name.data(), name.size());
  socklen_t length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
  if (name.front() == '@') {
    addr.sun_path[0] = '\0';  // abstract: the length, not a terminator, delimits the name
  } else {
    length += 1;  // include the terminating NUL of the path
  }

  const Socket socket;
  if (socket.fd() < 0) {
    return false;
  }
  ssize_t sent = -1;
  do {
    sent = ::sendto(socket.fd(), state.data(), state.size(), MSG_NOSIGNAL,
                    reinterpret_cast<const sockaddr*>(&addr), length);
  } while (sent < 0 && errno == EINTR);
  return sent >= 0 && static_cast<size_t>(sent) == state.size();
}

bool notify_ready() { return sd_notify_send("READY=1"); }

bool notify_stopping() { return sd_notify_send("STOPPING=1"); }

bool notify_status(std::string_view text) {
  std::string message = "STATUS=";
  message.append(text);
  for (size_t i = 7; i < message.size(); ++i) {
    if (message[i] == '\n') {
      message[i] = ' ';
    }
  }
  return sd_notify_send(message);
}

bool notify_watchdog() { return sd_notify_send("WATCHDOG=1"); }

std::optional<std::chrono::microseconds> watchdog_interval() {
  const auto usec = parse_decimal<unsigned long long>(std::getenv("WATCHDOG_USEC"));
  if (!usec || *usec == 0 ||
      *usec > static_cast<unsigned long long>(std::chrono::microseconds::max().count())) {
    return std::nullopt;
  }
  // WATCHDOG_PID names the process the watchdog is meant for; children that inherited the
  // environment must not ping on its behalf.
  if (const char* pid_text = std::getenv("WATCHDOG_PID"); pid_text != nullptr) {
    const auto pid = parse_decimal<pid_t>(pid_text);
    if (!pid || *pid != ::getpid()) {
      return std::nullopt;
    }
  }
  return std::chrono::microseconds(static_cast<std::chrono::microseconds::rep>(*usec));
}

}  // namespace apo
