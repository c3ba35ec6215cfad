#include "notify_socket.hpp"

#include <stddef.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include <sys/socket.h>
#include <sys/un.h>

namespace apo::launch {

NotifySocket::NotifySocket(std::string path) : path_(std::move(path)) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() + 1 > sizeof(addr.sun_path)) {
    throw std::system_error(ENAMETOOLONG, std::generic_category(), "notify socket " + path_);
  }
  std::memcpy(addr.sun_path, path_.c_str(), path_.size() + 1);
  fd_.reset(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd_.valid()) {
    throw_errno("socket");
  }
  const auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path_.size() + 1);
  if (::bind(fd_.get(), reinterpret_cast<const sockaddr*>(&addr), length) != 0) {
    throw_errno(("bind " + path_).c_str());
  }
}

NotifySocket::~NotifySocket() { ::unlink(path_.c_str()); }

std::vector<std::string> NotifySocket::receive_all() {
  std::vector<std::string> messages;
  char buffer[8192];
  while (true) {
    const ssize_t n = ::recv(fd_.get(), buffer, sizeof(buffer), MSG_TRUNC);
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      break;  // EAGAIN: drained
    }
    if (static_cast<size_t>(n) > sizeof(buffer)) {
      continue;  // truncated: not a message we can trust
    }
    messages.emplace_back(buffer, static_cast<size_t>(n));
  }
  return messages;
}

std::vector<std::pair<std::string, std::string>> parse_notify_message(std::string_view message) {
  std::vector<std::pair<std::string, std::string>> assignments;
  while (!message.empty()) {
    const size_t newline = message.find('\n');
    const std::string_view line = message.substr(0, newline);
    message.remove_prefix(newline == std::string_view::npos ? message.size() : newline + 1);
    const size_t equals = line.find('=');
    if (equals != std::string_view::npos && equals > 0) {
      assignments.emplace_back(line.substr(0, equals), line.substr(equals + 1));
    }
  }
  return assignments;
}

}  // namespace apo::launch
